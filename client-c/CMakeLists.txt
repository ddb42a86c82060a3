# The rangedik C/C++ client: librangedik_c (built by cargo from this crate), rangedik.h and the
# header-only rangedik.hpp, as the CMake targets
#   rangedik::rangedik         static library + headers (C and C++17)
#   rangedik::rangedik_shared  shared library + headers
# From a checkout: add_subdirectory(path/to/rangedik/client-c). Installed (cmake --install):
# find_package(rangedik CONFIG REQUIRED).
cmake_minimum_required(VERSION 3.21)
project(rangedik VERSION 0.1.0 LANGUAGES C CXX)

set(RANGEDIK_CARGO_PROFILE "release" CACHE STRING "cargo profile of librangedik_c: release or debug")
option(RANGEDIK_BUILD_EXAMPLES "Build servo_loop and the C ABI test" ${PROJECT_IS_TOP_LEVEL})
option(RANGEDIK_ASAN "Build the C ABI test with AddressSanitizer" OFF)

find_program(CARGO cargo REQUIRED HINTS "$ENV{HOME}/.cargo/bin")
find_package(Threads REQUIRED)

# Cargo builds into the workspace's target directory (or $CARGO_TARGET_DIR).
if(DEFINED ENV{CARGO_TARGET_DIR})
  set(RANGEDIK_CARGO_TARGET_DIR "$ENV{CARGO_TARGET_DIR}")
else()
  get_filename_component(RANGEDIK_CARGO_TARGET_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../target" ABSOLUTE)
endif()
if(RANGEDIK_CARGO_PROFILE STREQUAL "release")
  set(_rdk_cargo_flags --release)
  set(_rdk_out "${RANGEDIK_CARGO_TARGET_DIR}/release")
elseif(RANGEDIK_CARGO_PROFILE STREQUAL "debug")
  set(_rdk_cargo_flags)
  set(_rdk_out "${RANGEDIK_CARGO_TARGET_DIR}/debug")
else()
  message(FATAL_ERROR "RANGEDIK_CARGO_PROFILE must be release or debug, not ${RANGEDIK_CARGO_PROFILE}")
endif()
set(RANGEDIK_STATIC_LIBRARY "${_rdk_out}/librangedik_c.a")
set(RANGEDIK_SHARED_LIBRARY "${_rdk_out}/librangedik_c.so")

# Runs on every build; cargo's own check makes it a no-op when nothing changed.
add_custom_target(rangedik_cargo
  COMMAND "${CARGO}" build --locked -p rangedik-c ${_rdk_cargo_flags}
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  BYPRODUCTS "${RANGEDIK_STATIC_LIBRARY}" "${RANGEDIK_SHARED_LIBRARY}"
  COMMENT "cargo build -p rangedik-c (${RANGEDIK_CARGO_PROFILE})"
  USES_TERMINAL)

# What a Rust staticlib needs from the system (rustc --print native-static-libs).
set(RANGEDIK_SYSTEM_LIBRARIES Threads::Threads dl m rt)

add_library(rangedik_c_static STATIC IMPORTED GLOBAL)
set_target_properties(rangedik_c_static PROPERTIES IMPORTED_LOCATION "${RANGEDIK_STATIC_LIBRARY}")
add_library(rangedik_c_shared SHARED IMPORTED GLOBAL)
set_target_properties(rangedik_c_shared PROPERTIES
  IMPORTED_LOCATION "${RANGEDIK_SHARED_LIBRARY}" IMPORTED_NO_SONAME TRUE)

add_library(rangedik INTERFACE)
target_include_directories(rangedik INTERFACE
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>")
target_link_libraries(rangedik INTERFACE rangedik_c_static ${RANGEDIK_SYSTEM_LIBRARIES})
target_compile_features(rangedik INTERFACE cxx_std_17)
add_dependencies(rangedik rangedik_cargo)
add_library(rangedik::rangedik ALIAS rangedik)

add_library(rangedik_shared INTERFACE)
target_include_directories(rangedik_shared INTERFACE
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>")
target_link_libraries(rangedik_shared INTERFACE rangedik_c_shared)
target_compile_features(rangedik_shared INTERFACE cxx_std_17)
add_dependencies(rangedik_shared rangedik_cargo)
add_library(rangedik::rangedik_shared ALIAS rangedik_shared)

if(RANGEDIK_BUILD_EXAMPLES)
  add_executable(servo_loop examples/servo_loop.cpp)
  target_link_libraries(servo_loop PRIVATE rangedik::rangedik)
  add_executable(abi_test tests/abi_test.c)
  target_link_libraries(abi_test PRIVATE rangedik::rangedik)
  # The C and C++ snippets of README.md and docs/clients.md (tools/doc_blocks.py runs them).
  add_executable(doc_solve_c examples/doc_solve.c)
  target_link_libraries(doc_solve_c PRIVATE rangedik::rangedik)
  add_executable(doc_solve_cpp examples/doc_solve.cpp)
  target_link_libraries(doc_solve_cpp PRIVATE rangedik::rangedik)
  foreach(t servo_loop abi_test doc_solve_c doc_solve_cpp)
    target_compile_options(${t} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  endforeach()
  if(RANGEDIK_ASAN)
    target_compile_options(abi_test PRIVATE -fsanitize=address -fno-omit-frame-pointer)
    target_link_options(abi_test PRIVATE -fsanitize=address)
  endif()
  # The same test against the shared library.
  add_executable(abi_test_shared tests/abi_test.c)
  target_link_libraries(abi_test_shared PRIVATE rangedik::rangedik_shared m)
endif()

# Install: headers, both libraries, and the package config for find_package(rangedik).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(FILES include/rangedik.h include/rangedik.hpp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES "${RANGEDIK_STATIC_LIBRARY}" "${RANGEDIK_SHARED_LIBRARY}"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}")
configure_package_config_file(cmake/rangedikConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/rangedikConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/rangedik"
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/rangedikConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/rangedikConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/rangedikConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/rangedik")
