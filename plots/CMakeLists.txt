# The gnuplot scripts of `twin plot`, built into the program (see plot_scripts.cpp.in),
# and the command's shell test.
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
target_sources(twin PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/plot_scripts.cpp)

if(KR210_TWIN_BUILD_TESTS)
add_test(NAME plot_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/plot_cli_test.sh $<TARGET_FILE:twin>
         ${PROJECT_SOURCE_DIR}/tests/support/check.sh)
set_tests_properties(plot_cli_test PROPERTIES TIMEOUT 600)
endif()
