# The closed loop, wired once, for `twin plan`, plan-grid, the tests and the RSI
# endpoints: a planner streaming into the twin over RSI mode (closed_loop.hpp), the
# model store it plans from, and the RSI sensor client (sensor_client.hpp).
add_library(twin_closed_loop src/closed_loop.cpp src/sensor_client.cpp)
target_include_directories(twin_closed_loop PUBLIC include)
target_link_libraries(twin_closed_loop PUBLIC twin_sim twin_planner twin_limiter twin_rsi)

# Campaigns over the closed loop: the grid recorded under a truth, a planner over
# a split of motions, the robustness sweep over random cells.
add_library(twin_campaigns
  src/campaign.cpp
  src/robustness.cpp
  src/tune.cpp)
target_include_directories(twin_campaigns PUBLIC include)
target_link_libraries(twin_campaigns PUBLIC twin_closed_loop PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
# The (alpha, gamma) sweep (tune.hpp) returns its summary as JSON and plots its front.
target_link_libraries(twin_campaigns PUBLIC nlohmann_json::nlohmann_json PRIVATE twin_plots)

twin_add_test(truth_separation_test tests/truth_separation_test.cpp)
target_link_libraries(truth_separation_test PRIVATE twin_campaigns)

twin_add_test(tune_rows_test tests/tune_rows_test.cpp)
target_link_libraries(tune_rows_test PRIVATE twin_campaigns)
