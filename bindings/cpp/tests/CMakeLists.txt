# Tests of the header-only C++17 wrapper (bindings/cpp/varmotion.hpp).
add_executable(cpp_wrapper test_wrapper.cpp)
target_link_libraries(cpp_wrapper PRIVATE varmotion::cpp)
varmotion_strict_target(cpp_wrapper)
varmotion_add_test(cpp_wrapper cpp_wrapper "${PROJECT_SOURCE_DIR}/examples/scenes")
