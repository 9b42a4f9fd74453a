# Shared test support, and the cross-folder tests of chapter 2's findings.
add_library(twin_test_support OBJECT support/mujoco_test_env.cpp support/allocation_counter.cpp)
target_include_directories(twin_test_support PUBLIC support)
target_link_libraries(twin_test_support PUBLIC twin_models GTest::gtest)

twin_add_test(chapter2_findings_test chapter2_findings_test.cpp)
target_link_libraries(chapter2_findings_test PRIVATE twin_sim)

twin_add_test(ptp_vs_safe_brake_test ptp_vs_safe_brake_test.cpp)
target_link_libraries(ptp_vs_safe_brake_test PRIVATE twin_sim twin_planner)

twin_add_test(learned_limiter_test learned_limiter_test.cpp)
target_link_libraries(learned_limiter_test PRIVATE twin_campaigns twin_closed_loop twin_sim twin_limiter)

twin_add_test(closed_loop_test closed_loop_test.cpp)
target_link_libraries(closed_loop_test PRIVATE twin_closed_loop twin_campaigns)

# Planning only loads the learned models (it never trains them): the tests that
# plan have them trained first, into data/models (the thesis grid recorded
# where missing).
add_test(NAME models_fixture COMMAND $<TARGET_FILE:twin> train --models linear)
set_tests_properties(models_fixture PROPERTIES FIXTURES_SETUP models)

add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:twin>)
add_test(NAME cells_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cells_test.sh $<TARGET_FILE:twin>)
add_test(NAME mismatched_truth_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mismatched_truth_test.sh $<TARGET_FILE:twin>)
add_test(NAME demo_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh $<TARGET_FILE:twin>)
add_test(NAME target_stream_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/target_stream_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/examples/streams)
add_test(NAME own_cell_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/own_cell_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/examples)
# --robot URDF: the learner's model is the user's (the shipped URDF and meshes to derive one from).
add_test(NAME robot_model_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robot_model_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/models)
# Corrupt recordings, URDFs and envelopes: refused in one line, nothing written.
add_test(NAME bad_files_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_files_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/models)
set_tests_properties(cli_test cells_test mismatched_truth_test target_stream_test own_cell_test robot_model_test PROPERTIES
  FIXTURES_REQUIRED models)
# twin tune, sharded through the shipped GNU parallel recipe and merged.
add_test(NAME tune_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tune_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/cluster/tune-parallel.sh)
# ... and as a Slurm job array on a single-node Slurm the test starts (77: skipped).
add_test(NAME tune_slurm_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tune_slurm_test.sh $<TARGET_FILE:twin>
  ${PROJECT_SOURCE_DIR}/cluster)
set_tests_properties(tune_slurm_test PROPERTIES SKIP_RETURN_CODE 77)

# The RSI endpoints over loopback, one test per section of the script.
foreach(section lockstep timeout axiscorr axiscorrmon limiter-violation restart wrong-ipoc junk oversized third flood
    flood20k dead-robot empty program log-full silent)
  add_test(NAME rsi_loopback.${section} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rsi_loopback_test.sh
    $<TARGET_FILE:twin> ${PROJECT_SOURCE_DIR}/rsi/config/rsi_ethernet.xml ${section} $<TARGET_FILE:udp_flood>)
  set_tests_properties(rsi_loopback.${section} PROPERTIES FIXTURES_REQUIRED models)
endforeach()

# RSI configs of every shape through both endpoints.
add_test(NAME rsi_configs_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rsi_configs_test.sh $<TARGET_FILE:twin>)
set_tests_properties(rsi_configs_test PROPERTIES FIXTURES_REQUIRED models)

# The installed package, used by a project of its own (tests/consumer).
add_test(NAME consumer_package_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/consumer_test.sh
  ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER})
set_tests_properties(consumer_package_test PROPERTIES TIMEOUT 600)
