cmake_minimum_required(VERSION 3.22)
project(kr210_twin VERSION 0.4.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

option(KR210_TWIN_BUILD_TESTS "Build the tests (needs GoogleTest)" ON)
option(KR210_TWIN_BUILD_PYTHON "Build the Python module kr210_twin (needs pybind11 and python3-dev)" ON)
if(KR210_TWIN_BUILD_PYTHON)
  # The module links the static libraries into a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# Each folder finds the packages it uses. The libraries are installed as the CMake
# package kr210_twin (cmake/kr210_twin-config.cmake.in): one targets file per part,
# so that a part's dependencies are looked for only when it is asked for.
include(GNUInstallDirs)
set(TWIN_PACKAGE_PARTS planner rsi_message thesis_planners sim rsi)

# Installs a library as kr210_twin::<name> in the targets file of <part> and, unless
# NO_HEADERS, the folder's include/ tree.
function(twin_install target name part)
  cmake_parse_arguments(PARSE_ARGV 3 arg "NO_HEADERS" "" "")
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${target} EXPORT kr210_twin-${part}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(NOT arg_NO_HEADERS)
    install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()

if(KR210_TWIN_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

# Test helper: one gtest executable per folder, discovered into ctest. Without
# tests the folders skip their test lines (if(KR210_TWIN_BUILD_TESTS)).
function(twin_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE twin_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

# Data flow order: core, models -> limiter_emulator -> sim -> planner -> rsi; renders beside.
add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(limiter_emulator)
add_subdirectory(sim)
add_subdirectory(planner)
add_subdirectory(rsi)
add_subdirectory(renders)
add_subdirectory(apps/twin)
add_subdirectory(closed_loop)
add_subdirectory(benchmarks)
add_subdirectory(demo)
add_subdirectory(plots)
if(KR210_TWIN_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(KR210_TWIN_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(CMakePackageConfigHelpers)
set(TWIN_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/kr210_twin)
foreach(part IN LISTS TWIN_PACKAGE_PARTS)
  install(EXPORT kr210_twin-${part} NAMESPACE kr210_twin:: DESTINATION ${TWIN_CMAKE_DIR}
    FILE kr210_twin-${part}-targets.cmake)
endforeach()
configure_package_config_file(cmake/kr210_twin-config.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/kr210_twin-config.cmake
  INSTALL_DESTINATION ${TWIN_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/kr210_twin-config-version.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/kr210_twin-config.cmake ${CMAKE_CURRENT_BINARY_DIR}/kr210_twin-config-version.cmake
  cmake/kr210_twin-xgboost.cmake DESTINATION ${TWIN_CMAKE_DIR})
