find_package(tinyxml2 REQUIRED)

# The shipped example config, built in (rsi::example_config_text()).
file(READ config/rsi_ethernet.xml TWIN_RSI_EXAMPLE_CONFIG)
configure_file(src/example_config.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/example_config.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS config/rsi_ethernet.xml)

# The message layer on its own: config file, parse and write both directions.
add_library(twin_rsi
  src/config.cpp
  src/message.cpp
  src/robot_lock.cpp
  src/host.cpp
  src/udp.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/example_config.cpp)
target_include_directories(twin_rsi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# twin_core is header-only and needed at build time only, so the installed
# message layer still needs tinyxml2 alone.
target_link_libraries(twin_rsi PRIVATE tinyxml2::tinyxml2 $<BUILD_INTERFACE:twin_core>)
# Installed as kr210_twin::rsi_message (needs tinyxml2 only); kr210_twin::rsi adds
# the sensor client (closed_loop/CMakeLists.txt).
twin_install(twin_rsi rsi_message rsi_message)

# RSI traffic (message logs, pcap captures) into recordings: the learner's side,
# apart so that the message layer needs neither libpcap nor the limiter.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
add_library(twin_rsi_import src/import.cpp)
target_link_libraries(twin_rsi_import PUBLIC twin_rsi twin_limiter PRIVATE PkgConfig::PCAP)

if(KR210_TWIN_BUILD_TESTS)
twin_add_test(rsi_test tests/message_test.cpp tests/fuzz_test.cpp)
target_link_libraries(rsi_test PRIVATE twin_rsi)
target_compile_definitions(rsi_test PRIVATE TWIN_RSI_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")

# The fuzz tests once more, in objects of their own (the message layer compiled
# anew, no allocation counter) under ASan and UBSan. -fsanitize=undefined leaves
# out float-cast-overflow (a double out of an integer's range cast), so it is
# named; any finding aborts the test. ctest runs it with a bounded count, about a
# minute on one core.
option(KR210_TWIN_SANITIZED_FUZZ "Build rsi_fuzz_sanitized: the RSI fuzz tests under ASan and UBSan" ON)
if(KR210_TWIN_SANITIZED_FUZZ)
  set(TWIN_SANITIZE -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "${TWIN_SANITIZE}")
  set(CMAKE_REQUIRED_LINK_OPTIONS ${TWIN_SANITIZE})
  string(REPLACE ";" " " CMAKE_REQUIRED_FLAGS "${CMAKE_REQUIRED_FLAGS}")
  check_cxx_source_compiles("int main() { return 0; }" TWIN_HAVE_SANITIZERS)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
endif()
if(KR210_TWIN_SANITIZED_FUZZ AND TWIN_HAVE_SANITIZERS)
  add_executable(rsi_fuzz_sanitized tests/fuzz_test.cpp src/message.cpp src/config.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/example_config.cpp)
  target_include_directories(rsi_fuzz_sanitized PRIVATE include)
  target_compile_options(rsi_fuzz_sanitized PRIVATE ${TWIN_SANITIZE} -fno-omit-frame-pointer -g -O1)
  target_link_options(rsi_fuzz_sanitized PRIVATE ${TWIN_SANITIZE})
  target_link_libraries(rsi_fuzz_sanitized PRIVATE tinyxml2::tinyxml2 twin_core GTest::gtest_main)
  target_compile_definitions(rsi_fuzz_sanitized PRIVATE TWIN_RSI_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
  add_test(NAME rsi_fuzz_sanitized COMMAND rsi_fuzz_sanitized)
  set_tests_properties(rsi_fuzz_sanitized PROPERTIES TIMEOUT 600
    ENVIRONMENT "TWIN_FUZZ_COUNT=1500000;UBSAN_OPTIONS=print_stacktrace=1;ASAN_OPTIONS=detect_leaks=1")
elseif(KR210_TWIN_SANITIZED_FUZZ)
  message(WARNING "rsi_fuzz_sanitized: the compiler builds no ASan/UBSan program; the sanitized fuzz is left out")
endif()

twin_add_test(robot_lock_test tests/robot_lock_test.cpp)
target_link_libraries(robot_lock_test PRIVATE twin_rsi)

# The loopback tests' third sender at a rate it measures (tests/rsi_loopback_test.sh).
add_executable(udp_flood tests/udp_flood.cpp)
target_link_libraries(udp_flood PRIVATE twin_rsi)
endif()
