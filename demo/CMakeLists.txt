find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# The main job (`twin demo`): every library once, end to end, into a report folder.
add_library(twin_demo src/demo.cpp src/report_page.cpp)
target_include_directories(twin_demo PUBLIC include)
target_link_libraries(twin_demo PUBLIC nlohmann_json::nlohmann_json
  PRIVATE twin_campaigns twin_closed_loop twin_plots twin_renders Threads::Threads)
