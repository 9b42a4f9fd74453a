cmake_minimum_required(VERSION 3.22)
project(kr210_twin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(mujoco REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Ceres REQUIRED)

enable_testing()
include(GoogleTest)

# Test helper: one gtest executable per folder, discovered into ctest.
function(twin_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE twin_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

# Data flow order: models -> limiter_emulator -> sim -> planner -> rsi; renders beside.
add_subdirectory(models)
add_subdirectory(limiter_emulator)
add_subdirectory(sim)
add_subdirectory(planner)
add_subdirectory(rsi)
add_subdirectory(apps/twin)
add_subdirectory(tests)
