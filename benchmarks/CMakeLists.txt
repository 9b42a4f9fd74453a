find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# The speed benchmarks behind `twin bench` and the README's speed tables.
add_library(twin_benchmarks src/benchmarks.cpp)
target_include_directories(twin_benchmarks PUBLIC include)
target_link_libraries(twin_benchmarks PUBLIC twin_campaigns twin_closed_loop nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads)
