# C and C++ smoke tests of the varmotion C ABI (see varmotion_add_test in the top-level file
# for the memcheck_<test> twins run under valgrind).

# Header compile tests: the header alone, included twice, as C99 and as C++17, with static
# checks of the vm_pose layout.
add_executable(header_c99 header_c99.c)
target_link_libraries(header_c99 PRIVATE varmotion::varmotion)
varmotion_strict_target(header_c99)
varmotion_add_test(header_c99 header_c99)

add_executable(header_cxx17 header_cxx17.cpp)
target_link_libraries(header_cxx17 PRIVATE varmotion::varmotion)
varmotion_strict_target(header_cxx17)
varmotion_add_test(header_cxx17 header_cxx17)

# Version macros against the library and against Cargo.toml's version; built twice to check
# that both the shared and the static library link.
foreach(_kind IN ITEMS shared static)
  add_executable(version_${_kind} version.c)
  varmotion_strict_target(version_${_kind})
  target_compile_definitions(version_${_kind} PRIVATE
    VM_TEST_CARGO_VERSION="${VARMOTION_CARGO_VERSION}")
  varmotion_add_test(version_${_kind} version_${_kind})
endforeach()
target_link_libraries(version_shared PRIVATE varmotion::varmotion)
target_link_libraries(version_static PRIVATE varmotion::static)

foreach(_name IN ITEMS lifecycle errors scene)
  add_executable(${_name} ${_name}.c)
  target_link_libraries(${_name} PRIVATE varmotion::varmotion)
  varmotion_strict_target(${_name})
  varmotion_add_test(${_name} ${_name})
endforeach()

# C++: RAII handles and concurrent solves sharing const handles.
find_package(Threads REQUIRED)
add_executable(raii_cxx17 raii_cxx17.cpp)
target_link_libraries(raii_cxx17 PRIVATE varmotion::varmotion Threads::Threads)
varmotion_strict_target(raii_cxx17)
varmotion_add_test(raii_cxx17 raii_cxx17)

# Regression test: CMD near the medial axis (adjacent keys nearly half a turn apart) falls
# back to the geodesic instead of jumping between two output poses.
add_executable(cmd_medial_axis cmd_medial_axis.c)
target_link_libraries(cmd_medial_axis PRIVATE varmotion::varmotion)
varmotion_strict_target(cmd_medial_axis)
varmotion_add_test(cmd_medial_axis cmd_medial_axis)

# Curves on surfaces: sphere, box mesh, implicit torus through a callback, errors, smoothing.
add_executable(surface surface.c)
target_link_libraries(surface PRIVATE varmotion::varmotion)
varmotion_strict_target(surface)
varmotion_add_test(surface surface)
# Obstacle avoidance: vm_solve with the enclosing-ball and automatic methods among pillars,
# vm_plan_path and its accessors, the obstacle error statuses.
add_executable(obstacles obstacles.c)
target_link_libraries(obstacles PRIVATE varmotion::varmotion)
varmotion_strict_target(obstacles)
varmotion_add_test(obstacles obstacles)
# Mesh files (OBJ, binary STL) into a body and an obstacle, and a motion written as .glb.
add_executable(files files.c)
target_link_libraries(files PRIVATE varmotion::varmotion)
varmotion_strict_target(files)
varmotion_add_test(files files "${CMAKE_CURRENT_BINARY_DIR}")
# JSON scene files: the pillars and cyclic scenes of examples/scenes loaded, read back, solved
# (vm_solve from the built handles and vm_scene_file_solve) and checked; the file errors.
add_executable(scene_file scene_file.c)
target_link_libraries(scene_file PRIVATE varmotion::varmotion)
varmotion_strict_target(scene_file)
varmotion_add_test(scene_file scene_file "${PROJECT_SOURCE_DIR}/examples/scenes"
                   "${CMAKE_CURRENT_BINARY_DIR}")
