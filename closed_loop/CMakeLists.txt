# Campaigns over the closed loop: the grid recorded under a truth, a planner over
# a split of motions, the robustness sweep over random cells.
add_library(twin_campaigns
  src/campaign.cpp
  src/robustness.cpp)
target_include_directories(twin_campaigns PUBLIC include)
target_link_libraries(twin_campaigns PUBLIC twin_closed_loop PRIVATE nlohmann_json::nlohmann_json Threads::Threads)

twin_add_test(truth_separation_test tests/truth_separation_test.cpp)
target_link_libraries(truth_separation_test PRIVATE twin_campaigns)
