// kr210_twin: the twin, its Limiters and the planners from Python. Each function
// is the library call the `twin` program makes for the same command, so the
// errors are the same one-line messages (std::invalid_argument -> ValueError,
// std::runtime_error -> RuntimeError) and the units are the command line's:
// KUKA's deg and mm (per s^n), kg, s.
#include "bindings.hpp"

PYBIND11_MODULE(kr210_twin, m) {
  m.doc() = "The KR 210 R2700 extra digital twin: emulated KR C4, Limiters, learning and planners";
  twin::python::bind_sim(m);
  twin::python::bind_limiter(m);
  twin::python::bind_closed_loop(m);
}
