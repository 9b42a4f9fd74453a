add_executable(twin main.cpp record.cpp bench.cpp model.cpp learn.cpp)
target_link_libraries(twin PRIVATE twin_sim twin_limiter twin_models CLI11::CLI11 nlohmann_json::nlohmann_json
  Threads::Threads)
