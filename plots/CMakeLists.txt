# twin_plots: thesis-style figures drawn by gnuplot (plots.hpp), its scripts built
# into the library (see plot_scripts.cpp.in), and the commands' shell test.
set(TWIN_PLOT_KINDS prediction peaks trace stops front robustness)
foreach(kind IN LISTS TWIN_PLOT_KINDS)
  file(READ ${kind}.gp TWIN_PLOT_${kind})
  # The raw string literal ends at this delimiter: a script must not contain it.
  string(FIND "${TWIN_PLOT_${kind}}" ")twin_gp\"" clash)
  if(NOT clash EQUAL -1)
    message(FATAL_ERROR "plots/${kind}.gp contains the delimiter )twin_gp\"")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${kind}.gp)
endforeach()
configure_file(plot_scripts.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/plot_scripts.cpp @ONLY)
find_package(nlohmann_json REQUIRED)
add_library(twin_plots src/plot.cpp src/gnuplot.cpp src/peaks.cpp ${CMAKE_CURRENT_BINARY_DIR}/plot_scripts.cpp)
target_include_directories(twin_plots PUBLIC include)
target_link_libraries(twin_plots PUBLIC nlohmann_json::nlohmann_json PRIVATE twin_sim twin_limiter twin_models)
target_link_libraries(twin PRIVATE twin_plots)

if(KR210_TWIN_BUILD_TESTS)
add_test(NAME plot_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/plot_cli_test.sh $<TARGET_FILE:twin>
         ${PROJECT_SOURCE_DIR}/tests/support/check.sh)
set_tests_properties(plot_cli_test PROPERTIES TIMEOUT 600)
endif()
