add_library(twin_planner
  src/following_monitor.cpp
  src/planner.cpp
  src/safe_brake.cpp
  src/thesis_planners.cpp)
target_include_directories(twin_planner PUBLIC include)
target_link_libraries(twin_planner PUBLIC twin_limiter PRIVATE Ceres::ceres)

twin_add_test(planner_test tests/thesis_planners_test.cpp)
target_link_libraries(planner_test PRIVATE twin_planner)

twin_add_test(safe_brake_test tests/safe_brake_test.cpp)
target_link_libraries(safe_brake_test PRIVATE twin_planner)

twin_add_test(following_monitor_test tests/following_monitor_test.cpp)
target_link_libraries(following_monitor_test PRIVATE twin_planner)
