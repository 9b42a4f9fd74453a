add_library(twin_planner
  src/planner.cpp)
target_include_directories(twin_planner PUBLIC include)
target_link_libraries(twin_planner PUBLIC twin_limiter PRIVATE Ceres::ceres)
