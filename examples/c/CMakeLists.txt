# C examples; each is also a CTest test (it must run to completion and exit 0).
add_executable(quickstart quickstart.c)
target_link_libraries(quickstart PRIVATE varmotion::varmotion)
varmotion_strict_target(quickstart)
varmotion_add_test(example_quickstart quickstart)
