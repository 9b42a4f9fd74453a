find_package(nlohmann_json REQUIRED)
include(${PROJECT_SOURCE_DIR}/cmake/kr210_twin-xgboost.cmake)
if(NOT kr210_twin_xgboost_FOUND)
  message(FATAL_ERROR "XGBoost not found: xgboost/c_api.h and libxgboost are needed")
endif()

add_library(twin_limiter
  src/reference_limiter.cpp
  src/derivation.cpp
  src/recording.cpp
  src/dataset.cpp
  src/bounds_predictor.cpp
  src/training.cpp
  src/envelope.cpp
  src/learned_limiter.cpp
  src/plausible.cpp)
target_include_directories(twin_limiter PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(twin_limiter PUBLIC twin_models PRIVATE nlohmann_json::nlohmann_json xgboost::xgboost)
twin_install(twin_limiter limiter sim)

if(KR210_TWIN_BUILD_TESTS)
twin_add_test(limiter_test tests/reference_limiter_test.cpp tests/derivation_test.cpp tests/recording_test.cpp
  tests/learning_test.cpp)
target_link_libraries(limiter_test PRIVATE twin_limiter)
endif()
