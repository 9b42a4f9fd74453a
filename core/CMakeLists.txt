# What every folder shares and nothing heavy: the axes, KUKA units, the Limiter's
# interface. Header-only, so that the planner links without MuJoCo.
add_library(twin_core INTERFACE)
target_include_directories(twin_core INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
twin_install(twin_core core planner)
