find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

add_executable(twin main.cpp record.cpp bench.cpp model.cpp learn.cpp plan.cpp rsi_endpoints.cpp import.cpp render.cpp plot.cpp demo.cpp tune.cpp robustness.cpp)
target_compile_definitions(twin PRIVATE TWIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(twin PRIVATE twin_benchmarks twin_campaigns twin_closed_loop twin_renders twin_rsi twin_sim twin_planner twin_limiter twin_models CLI11::CLI11
  nlohmann_json::nlohmann_json Threads::Threads)

# twin import reads captures (pcap and pcapng) through libpcap.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
target_link_libraries(twin PRIVATE PkgConfig::PCAP)
