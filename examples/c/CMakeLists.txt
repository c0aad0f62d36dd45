# C examples; each is also a CTest test (it must run to completion and exit 0).
add_executable(quickstart quickstart.c)
target_link_libraries(quickstart PRIVATE varmotion::varmotion)
varmotion_strict_target(quickstart)
varmotion_add_test(example_quickstart quickstart)

add_executable(obstacles_example obstacles.c)
set_target_properties(obstacles_example PROPERTIES OUTPUT_NAME obstacles)
target_link_libraries(obstacles_example PRIVATE varmotion::varmotion)
varmotion_strict_target(obstacles_example)
varmotion_add_test(example_obstacles obstacles_example)
