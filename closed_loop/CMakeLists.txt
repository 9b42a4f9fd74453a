find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# The closed loop, wired once, for `twin plan`, plan-grid, the tests and the RSI
# endpoints: a planner streaming into the twin over RSI mode (closed_loop.hpp), the
# model store it plans from, the fake robot behind the RSI protocol (fake_robot.hpp)
# and the RSI sensor client (sensor_client.hpp).
# The sensor client apart (twin_sensor_client): the streaming planner, its bounds
# and the RSI client loop. It links no twin (sim): a client on a real cell needs
# none; the sim's headers it uses only for the motion's plain types.
add_library(twin_sensor_client src/streaming_planner.cpp src/sensor_client.cpp)
target_include_directories(twin_sensor_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sim/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(twin_sensor_client PUBLIC twin_planner twin_thesis_planners twin_ceres_horizon twin_limiter twin_rsi
  nlohmann_json::nlohmann_json)
twin_install(twin_sensor_client sensor_client rsi NO_HEADERS)
install(FILES include/twin/closed_loop/closed_loop.hpp include/twin/closed_loop/sensor_client.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/twin/closed_loop)
# kr210_twin::rsi, what a sensor on a cell links: the message, the config and the
# sensor client together.
add_library(twin_rsi_with_client INTERFACE)
target_link_libraries(twin_rsi_with_client INTERFACE twin_rsi twin_sensor_client)
twin_install(twin_rsi_with_client rsi rsi NO_HEADERS)
add_library(twin_closed_loop src/closed_loop.cpp src/fake_robot.cpp src/rsi_check.cpp)
target_include_directories(twin_closed_loop PUBLIC include)
target_link_libraries(twin_closed_loop PUBLIC twin_sensor_client twin_sim twin_planner twin_limiter twin_rsi
  nlohmann_json::nlohmann_json PRIVATE Threads::Threads)

# Campaigns over the closed loop: the grid recorded under a truth, a planner over
# a split of motions, the robustness sweep over random cells.
# The model store and the learning workflow (model_store.hpp, learning.hpp) and
# the runs' reports (run_report.hpp) live here: the default grid is recorded
# through the campaigns.
add_library(twin_campaigns
  src/campaign.cpp
  src/robustness.cpp
  src/model_store.cpp
  src/learning.cpp
  src/run_report.cpp
  src/target_loop.cpp
  src/cell_import.cpp
  src/endpoints.cpp
  src/tune.cpp
  src/thesis_tables.cpp)
target_include_directories(twin_campaigns PUBLIC include)
# The (alpha, gamma) sweep (tune.hpp) plots its front.
target_link_libraries(twin_campaigns PUBLIC twin_closed_loop nlohmann_json::nlohmann_json PRIVATE Threads::Threads twin_plots)

if(KR210_TWIN_BUILD_TESTS)
twin_add_test(truth_separation_test tests/truth_separation_test.cpp)
target_link_libraries(truth_separation_test PRIVATE twin_campaigns)

twin_add_test(sensor_client_test tests/sensor_client_test.cpp)
target_link_libraries(sensor_client_test PRIVATE twin_sensor_client)

twin_add_test(tune_rows_test tests/tune_rows_test.cpp)
target_link_libraries(tune_rows_test PRIVATE twin_campaigns)
endif()
