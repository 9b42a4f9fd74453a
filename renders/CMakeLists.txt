find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# OSMesa is the only GL library linked: MuJoCo loads its GL functions from the
# process, and libEGL or libGL beside it would take those calls elsewhere.
find_library(OSMESA_LIBRARY NAMES OSMesa REQUIRED)
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)

# Off-screen frames (OSMesa), PNG stills (libpng) and MP4 videos (the ffmpeg program).
add_library(twin_renders
  src/renderer.cpp
  src/png.cpp
  src/video.cpp
  src/render_job.cpp
  src/signal_stop.cpp)
target_include_directories(twin_renders PUBLIC include PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(twin_renders PUBLIC twin_models PRIVATE ${OSMESA_LIBRARY} PNG::PNG Threads::Threads)
# render_job.hpp: recordings and the thesis's poses as pictures, for `twin render` and the demo.
find_package(nlohmann_json REQUIRED)
target_link_libraries(twin_renders PUBLIC nlohmann_json::nlohmann_json PRIVATE twin_sim twin_limiter)

if(KR210_TWIN_BUILD_TESTS)
twin_add_test(render_test tests/render_test.cpp)
target_link_libraries(render_test PRIVATE twin_renders)

add_test(NAME render_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/render_cli_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/tests/support/check.sh)
endif()
