find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

add_executable(twin main.cpp record.cpp bench.cpp model.cpp learn.cpp plan.cpp rsi_endpoints.cpp import.cpp render.cpp plot.cpp demo.cpp tune.cpp robustness.cpp)
target_compile_definitions(twin PRIVATE TWIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(twin PRIVATE twin_demo twin_benchmarks twin_campaigns twin_closed_loop twin_renders twin_rsi_import twin_rsi twin_sim twin_planner twin_limiter twin_models CLI11::CLI11
  nlohmann_json::nlohmann_json Threads::Threads)

# The commit the program was built from, for the demo's report (stamped on every
# build, recompiled only when it changed).
set(TWIN_BUILD_INFO ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_custom_target(twin_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${TWIN_BUILD_INFO} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${TWIN_BUILD_INFO})
target_sources(twin PRIVATE ${TWIN_BUILD_INFO})
add_dependencies(twin twin_build_info)
