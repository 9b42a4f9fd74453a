// The parts of the module kr210_twin, one per library they bind.
#pragma once
#include <pybind11/pybind11.h>

namespace twin::python {

namespace py = pybind11;

// Robot (the tool it carries and the cell it plays), PTP and program runs on the
// emulated controller, and the Motion they return.
void bind_sim(py::module_& m);
// Limiters (the truth's or learned) at a state or along a Motion; train, evaluate, record_grid.
void bind_limiter(py::module_& m);
// plan() (a closed-loop run, its summary and trace) and Planner (stepped from Python, its bounds a callable).
void bind_closed_loop(py::module_& m);

}  // namespace twin::python
