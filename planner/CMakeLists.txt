find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)

# Safe-brake, the planner interface and the following monitor: the core and Eigen,
# nothing else (no MuJoCo, no Ceres), so that a program streaming to a robot links light.
add_library(twin_planner
  src/following_monitor.cpp
  src/function_bounds.cpp
  src/planner.cpp
  src/safe_brake.cpp
  src/target_follower.cpp
  src/target_stream.cpp)
target_include_directories(twin_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(twin_planner PUBLIC twin_core PRIVATE Eigen3::Eigen)
twin_install(twin_planner planner planner)

# The thesis's planners, on Ceres.
add_library(twin_thesis_planners src/thesis_planners.cpp)
target_link_libraries(twin_thesis_planners PUBLIC twin_planner PRIVATE Ceres::ceres)
twin_install(twin_thesis_planners thesis_planners thesis_planners NO_HEADERS)

# Ours on Ceres: a receding horizon on safe-brake's path, safe-brake its fallback,
# and after a moving target, follow its fallback; installed in the Ceres part
# (thesis_planners), beside the thesis's.
add_library(twin_ceres_horizon src/ceres_horizon.cpp src/ceres_follow.cpp)
target_link_libraries(twin_ceres_horizon PUBLIC twin_planner PRIVATE Ceres::ceres)
twin_install(twin_ceres_horizon ceres_horizon thesis_planners NO_HEADERS)

if(KR210_TWIN_BUILD_TESTS)
twin_add_test(planner_test tests/thesis_planners_test.cpp)
target_link_libraries(planner_test PRIVATE twin_thesis_planners)

twin_add_test(safe_brake_test tests/safe_brake_test.cpp)
target_link_libraries(safe_brake_test PRIVATE twin_planner)

twin_add_test(target_follower_test tests/target_follower_test.cpp)
target_link_libraries(target_follower_test PRIVATE twin_planner)

twin_add_test(function_bounds_test tests/function_bounds_test.cpp)
target_link_libraries(function_bounds_test PRIVATE twin_planner)

twin_add_test(following_monitor_test tests/following_monitor_test.cpp)
target_link_libraries(following_monitor_test PRIVATE twin_planner)

twin_add_test(ceres_horizon_test tests/ceres_horizon_test.cpp)
target_link_libraries(ceres_horizon_test PRIVATE twin_ceres_horizon)

twin_add_test(ceres_follow_test tests/ceres_follow_test.cpp)
target_link_libraries(ceres_follow_test PRIVATE twin_ceres_horizon)
endif()
