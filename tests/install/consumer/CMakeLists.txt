# A tiny consumer of an installed varmotion: find_package, then the shared, static and C++
# targets. Configured by tests/install/check.sh with CMAKE_PREFIX_PATH at the install prefix.
cmake_minimum_required(VERSION 3.16)
project(varmotion_consumer LANGUAGES C CXX)
find_package(varmotion 0.1 REQUIRED)
add_executable(consumer_shared main.c)
target_link_libraries(consumer_shared PRIVATE varmotion::varmotion)
add_executable(consumer_static main.c)
target_link_libraries(consumer_static PRIVATE varmotion::static)
add_executable(consumer_cpp main.cpp)
target_link_libraries(consumer_cpp PRIVATE varmotion::cpp)
