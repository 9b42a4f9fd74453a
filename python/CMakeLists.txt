# The Python module kr210_twin: the same libraries the `twin` program wires,
# bound with pybind11 (Debian's pybind11-dev) for Debian's python3. Built into
# build/python/, where the tests and `./twin` point the interpreter.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(kr210_twin MODULE
  src/module.cpp
  src/arrays.cpp
  src/bind_sim.cpp
  src/bind_limiter.cpp
  src/bind_closed_loop.cpp)
target_link_libraries(kr210_twin PRIVATE twin_campaigns twin_sim twin_limiter twin_models)
set_target_properties(kr210_twin PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)

if(KR210_TWIN_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;KR210_TWIN_SOURCE=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
