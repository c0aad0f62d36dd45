# Top-level CMake build for the varmotion C ABI: builds (or reuses) the Rust library with
# cargo, exposes it as IMPORTED targets, and builds the C/C++ smoke tests and examples.
#
#   cmake -S . -B build && cmake --build build && (cd build && ctest --output-on-failure)
#
# Options: VARMOTION_CARGO_BUILD (ON: run cargo; OFF: use the library in VARMOTION_LIB_DIR),
# VARMOTION_SANITIZE (ASan + UBSan for the tests), VARMOTION_MEMCHECK (valgrind twins of the
# tests, only in non-sanitized builds). scripts/test.sh configures both variants.
#
# Targets for consumers:
#   varmotion::varmotion  the shared library (target/release/libvarmotion.so)
#   varmotion::static     the static library (target/release/libvarmotion.a) plus the system
#                         libraries the Rust standard library needs
#   varmotion::cpp        the header-only C++17 wrapper (bindings/cpp/varmotion.hpp) on top of
#                         the shared library
# `cmake --install` puts the header(s), both libraries, a CMake package configuration
# (find_package(varmotion)) and a pkg-config file (varmotion.pc) under CMAKE_INSTALL_PREFIX.
cmake_minimum_required(VERSION 3.16)
project(varmotion LANGUAGES C CXX)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(VARMOTION_CARGO_BUILD "Run 'cargo build --release' as part of the build" ON)
option(VARMOTION_SANITIZE "Build the C/C++ tests with -fsanitize=address,undefined" OFF)
option(VARMOTION_MEMCHECK "Add memcheck_<test> CTest entries running the tests under valgrind"
       ON)
# Where `cargo build --release` puts the library (honouring CARGO_TARGET_DIR like cargo).
if(DEFINED ENV{CARGO_TARGET_DIR} AND NOT "$ENV{CARGO_TARGET_DIR}" STREQUAL "")
  get_filename_component(_vm_cargo_release "$ENV{CARGO_TARGET_DIR}/release" ABSOLUTE
                         BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
else()
  set(_vm_cargo_release "${CMAKE_CURRENT_SOURCE_DIR}/target/release")
endif()
set(VARMOTION_LIB_DIR "${_vm_cargo_release}"
    CACHE PATH "Directory holding libvarmotion.so and libvarmotion.a")

set(VARMOTION_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/include")
set(VARMOTION_SHARED_LIB
    "${VARMOTION_LIB_DIR}/${CMAKE_SHARED_LIBRARY_PREFIX}varmotion${CMAKE_SHARED_LIBRARY_SUFFIX}")
set(VARMOTION_STATIC_LIB
    "${VARMOTION_LIB_DIR}/${CMAKE_STATIC_LIBRARY_PREFIX}varmotion${CMAKE_STATIC_LIBRARY_SUFFIX}")

# The crate version, so that a test can compare it with the header's VM_VERSION_* macros.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" _vm_version_line
     REGEX "^version[ \t]*=[ \t]*\"[^\"]+\"" LIMIT_COUNT 1)
string(REGEX REPLACE "^version[ \t]*=[ \t]*\"([^\"]+)\".*" "\\1" VARMOTION_CARGO_VERSION
       "${_vm_version_line}")
if(NOT VARMOTION_CARGO_VERSION)
  message(FATAL_ERROR "could not read the package version from Cargo.toml")
endif()

if(VARMOTION_CARGO_BUILD)
  find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin")
  if(NOT CARGO_EXECUTABLE)
    message(FATAL_ERROR "cargo not found; install Rust or configure with "
                        "-DVARMOTION_CARGO_BUILD=OFF -DVARMOTION_LIB_DIR=<dir with the library>")
  endif()
  if(NOT VARMOTION_LIB_DIR STREQUAL _vm_cargo_release)
    message(WARNING "VARMOTION_CARGO_BUILD=ON builds into ${_vm_cargo_release}, "
                    "but VARMOTION_LIB_DIR is ${VARMOTION_LIB_DIR}")
  endif()
  # Always out of date: cargo decides itself whether anything needs rebuilding.
  add_custom_target(varmotion_cargo ALL
    COMMAND "${CARGO_EXECUTABLE}" build --release
    WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
    BYPRODUCTS "${VARMOTION_SHARED_LIB}" "${VARMOTION_STATIC_LIB}"
    COMMENT "cargo build --release"
    USES_TERMINAL)
else()
  foreach(_lib IN ITEMS "${VARMOTION_SHARED_LIB}" "${VARMOTION_STATIC_LIB}")
    if(NOT EXISTS "${_lib}")
      message(FATAL_ERROR "${_lib} does not exist: run 'cargo build --release' first or set "
                          "VARMOTION_LIB_DIR")
    endif()
  endforeach()
endif()

# The cdylib has no SONAME, so let CMake link it as -lvarmotion (NEEDED: libvarmotion.so)
# instead of by absolute path; the build-tree RPATH then points at VARMOTION_LIB_DIR.
add_library(varmotion::varmotion SHARED IMPORTED GLOBAL)
set_target_properties(varmotion::varmotion PROPERTIES
  IMPORTED_LOCATION "${VARMOTION_SHARED_LIB}"
  IMPORTED_NO_SONAME TRUE
  INTERFACE_INCLUDE_DIRECTORIES "${VARMOTION_INCLUDE_DIR}")

add_library(varmotion::static STATIC IMPORTED GLOBAL)
set_target_properties(varmotion::static PROPERTIES
  IMPORTED_LOCATION "${VARMOTION_STATIC_LIB}"
  INTERFACE_INCLUDE_DIRECTORIES "${VARMOTION_INCLUDE_DIR}")
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  # What `cargo rustc -- --print native-static-libs` lists for the Rust standard library.
  set(THREADS_PREFER_PTHREAD_FLAG ON)
  find_package(Threads REQUIRED)
  set_property(TARGET varmotion::static PROPERTY INTERFACE_LINK_LIBRARIES
               Threads::Threads ${CMAKE_DL_LIBS} m rt util gcc_s)
endif()

add_library(varmotion::cpp INTERFACE IMPORTED GLOBAL)
set_target_properties(varmotion::cpp PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_SOURCE_DIR}/bindings/cpp"
  INTERFACE_LINK_LIBRARIES varmotion::varmotion
  INTERFACE_COMPILE_FEATURES cxx_std_17)

if(VARMOTION_CARGO_BUILD)
  # Dependencies of imported targets are followed by everything that links them.
  add_dependencies(varmotion::varmotion varmotion_cargo)
  add_dependencies(varmotion::static varmotion_cargo)
endif()

# --- Installation ---------------------------------------------------------------------------

install(FILES "${VARMOTION_INCLUDE_DIR}/varmotion.h" "${CMAKE_CURRENT_SOURCE_DIR}/bindings/cpp/varmotion.hpp"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES "${VARMOTION_SHARED_LIB}" "${VARMOTION_STATIC_LIB}"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}")
set(_vm_cmake_dir "${CMAKE_INSTALL_LIBDIR}/cmake/varmotion")
file(RELATIVE_PATH VARMOTION_CONFIG_TO_PREFIX "/${_vm_cmake_dir}" "/")
get_filename_component(VARMOTION_SHARED_NAME "${VARMOTION_SHARED_LIB}" NAME)
get_filename_component(VARMOTION_STATIC_NAME "${VARMOTION_STATIC_LIB}" NAME)
configure_file(cmake/varmotionConfig.cmake.in
               "${CMAKE_CURRENT_BINARY_DIR}/varmotionConfig.cmake" @ONLY)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/varmotionConfigVersion.cmake"
                                 VERSION "${VARMOTION_CARGO_VERSION}"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/varmotionConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/varmotionConfigVersion.cmake"
        DESTINATION "${_vm_cmake_dir}")
# Relocatable: prefix relative to the .pc file, so `cmake --install --prefix DIR` works.
file(RELATIVE_PATH VARMOTION_PC_TO_PREFIX "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
string(REGEX REPLACE "/$" "" VARMOTION_PC_TO_PREFIX "${VARMOTION_PC_TO_PREFIX}")
configure_file(cmake/varmotion.pc.in "${CMAKE_CURRENT_BINARY_DIR}/varmotion.pc" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/varmotion.pc"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")

# --- Tests and examples -------------------------------------------------------------------

# Strict warnings, the language standard and (optionally) sanitizers for a C or C++ target.
function(varmotion_strict_target target)
  set_target_properties(${target} PROPERTIES
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror -pedantic)
  if(UNIX)
    target_link_libraries(${target} PRIVATE m) # the tests use <math.h> themselves
  endif()
  if(VARMOTION_SANITIZE)
    set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_compile_options(${target} PRIVATE ${_san})
    target_link_options(${target} PRIVATE ${_san})
  endif()
endfunction()

# ASan and valgrind cannot be combined: memcheck entries only in non-sanitized builds.
set(_vm_memcheck OFF)
if(VARMOTION_MEMCHECK AND NOT VARMOTION_SANITIZE)
  find_program(VALGRIND_EXECUTABLE valgrind)
  if(VALGRIND_EXECUTABLE)
    set(_vm_memcheck ON)
  else()
    message(STATUS "varmotion: valgrind not found, no memcheck_<test> entries")
  endif()
endif()
message(STATUS "varmotion: library from ${VARMOTION_LIB_DIR} (cargo build: "
               "${VARMOTION_CARGO_BUILD}), sanitizers: ${VARMOTION_SANITIZE}, "
               "memcheck: ${_vm_memcheck}")

# Registers `target` as the CTest test `name` and, when memcheck is on, as `memcheck_<name>`
# under valgrind (label "memcheck"). Rust's std keeps a few "still reachable" blocks at exit;
# only definite and indirect leaks fail.
function(varmotion_add_test name target)
  add_test(NAME ${name} COMMAND ${target} ${ARGN})
  if(VARMOTION_SANITIZE)
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=print_stacktrace=1")
  endif()
  if(_vm_memcheck)
    add_test(NAME memcheck_${name}
      COMMAND "${VALGRIND_EXECUTABLE}" -q --error-exitcode=1 --leak-check=full
              --errors-for-leak-kinds=definite,indirect $<TARGET_FILE:${target}> ${ARGN})
    set_tests_properties(memcheck_${name} PROPERTIES LABELS memcheck)
  endif()
endfunction()

enable_testing()
add_subdirectory(tests/c)
add_subdirectory(bindings/cpp/tests)
add_subdirectory(examples/c)
