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

# A JSON scene file loaded, solved and written as glTF (the cyclic scene: fast enough for the
# memcheck twin; `scene_file examples/scenes/pillars.json motion.glb` works the same).
add_executable(scene_file_example scene_file.c)
set_target_properties(scene_file_example PROPERTIES OUTPUT_NAME scene_file)
target_link_libraries(scene_file_example PRIVATE varmotion::varmotion)
varmotion_strict_target(scene_file_example)
varmotion_add_test(example_scene_file scene_file_example
                   "${PROJECT_SOURCE_DIR}/examples/scenes/cyclic.json"
                   "${CMAKE_CURRENT_BINARY_DIR}/scene_file_cyclic.glb")
