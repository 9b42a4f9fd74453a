add_library(twin_limiter
  src/limiter.cpp
  src/reference_limiter.cpp
  src/derivation.cpp
  src/recording.cpp)
target_include_directories(twin_limiter PUBLIC include)
target_link_libraries(twin_limiter PUBLIC twin_models)

twin_add_test(limiter_test tests/reference_limiter_test.cpp tests/derivation_test.cpp tests/recording_test.cpp)
target_link_libraries(limiter_test PRIVATE twin_limiter)
