# XGBoost ships no CMake package in Debian: its header and library are found directly.
find_path(XGBOOST_INCLUDE_DIR xgboost/c_api.h REQUIRED)
find_library(XGBOOST_LIBRARY xgboost REQUIRED)

add_library(twin_limiter
  src/limiter.cpp
  src/reference_limiter.cpp
  src/derivation.cpp
  src/recording.cpp
  src/dataset.cpp
  src/bounds_predictor.cpp
  src/training.cpp
  src/envelope.cpp
  src/learned_limiter.cpp)
target_include_directories(twin_limiter PUBLIC include)
target_include_directories(twin_limiter SYSTEM PRIVATE ${XGBOOST_INCLUDE_DIR})
target_link_libraries(twin_limiter PUBLIC twin_models PRIVATE nlohmann_json::nlohmann_json ${XGBOOST_LIBRARY})

twin_add_test(limiter_test tests/reference_limiter_test.cpp tests/derivation_test.cpp tests/recording_test.cpp
  tests/learning_test.cpp)
target_link_libraries(limiter_test PRIVATE twin_limiter)
