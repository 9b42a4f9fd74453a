// The closed loop from Python: plan() runs a planner against the twin as `twin
// plan` does, and Planner steps one cycle by cycle. Both can take their bounds
// from a Python callable (planner::FunctionBounds): slow, for trying a predictor
// before it is written in C++; `drive` and the RSI endpoints never see it.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "sim_types.hpp"
#include "twin/closed_loop/closed_loop.hpp"
#include "twin/closed_loop/model_store.hpp"
#include "twin/closed_loop/run_report.hpp"
#include "twin/planner/function_bounds.hpp"

namespace twin::python {

namespace {

using app::ClosedLoopSpec;
using models::JointVector;
using models::kAxes;

// The trace's per-axis columns, in write_trace's order.
constexpr const char* kTraceFields[] = {"q", "v", "a", "j", "q_measured", "v_bound", "a_upper", "a_lower", "j_bound", "target"};
constexpr size_t kFields = std::size(kTraceFields);

// One closed-loop run: its result, and the trace laid out once as NumPy wants it
// (a block of rows x axes per column) so that every array is a view.
struct Run {
  app::ClosedLoopResult result;
  std::vector<int> axes;           // the traced axes, the moving ones
  std::string summary;             // closed_loop_json, as `twin plan --json` prints it
  std::vector<double> t;           // per trace row
  std::vector<double> columns;     // kFields blocks of rows x axes
  std::vector<double> positions;   // measured, every cycle, KUKA units, x 7
};

std::shared_ptr<Run> make_run(app::ClosedLoopResult r, const std::vector<int>& axes) {
  auto run = std::make_shared<Run>();
  run->axes = axes;
  run->summary = closed_loop::closed_loop_json(r).dump();
  const size_t rows = r.trace.size(), n = axes.size();
  run->columns.assign(kFields * rows * n, 0.0);
  for (size_t k = 0; k < rows; ++k) {
    run->t.push_back(r.trace[k].t);
    for (size_t i = 0; i < n; ++i) {
      const app::TraceAxis& a = r.trace[k].axes[i];
      const double x[kFields] = {a.q, a.v, a.a, a.j, a.q_measured, a.v_bound, a.a_upper, a.a_lower, a.j_bound, a.target};
      for (size_t f = 0; f < kFields; ++f) run->columns[(f * rows + k) * n + i] = x[f];
    }
  }
  for (const JointVector& q : r.positions)
    for (int i = 0; i < kAxes; ++i) run->positions.push_back(models::to_kuka(i, q[i]));
  run->result = std::move(r);
  return run;
}

py::dict summary_dict(const Run& run) {
  return py::module_::import("json").attr("loads")(run.summary);
}

// The trace as `twin plan --trace` writes it: t, the ten columns (rows x axes),
// stop and braking (masks).
py::dict trace_dict(py::object self) {
  const Run& run = self.cast<const Run&>();
  const size_t rows = run.t.size(), n = run.axes.size();
  py::dict d;
  d["t"] = view(run.t, self);
  for (size_t f = 0; f < kFields; ++f)
    d[kTraceFields[f]] = view(run.columns.data() + f * rows * n, rows, n, n, self);
  py::array_t<bool> stop(rows), braking(rows);
  for (size_t k = 0; k < rows; ++k) {
    stop.mutable_at(k) = run.result.trace[k].stop;
    braking.mutable_at(k) = run.result.trace[k].braking;
  }
  for (py::array_t<bool>* mask : {&stop, &braking}) mask->attr("setflags")(py::arg("write") = false);
  d["stop"] = stop;
  d["braking"] = braking;
  return d;
}

py::array_t<double> kuka_array(const JointVector& values) {
  py::array_t<double> out(kAxes);
  for (int i = 0; i < kAxes; ++i) out.mutable_at(i) = values[i];
  return out;
}

// The user's callable as a FunctionBounds: f(q, v) with q, v of the seven axes
// (KUKA units) gives 7 rows of velocity, accel, jerk, or of velocity, accel_pos,
// accel_neg, jerk (magnitudes). It runs under the GIL, which plan() releases
// for the rest of the loop.
planner::FunctionBounds::Function python_bounds(py::function f) {
  return [f](const JointVector& q, const JointVector& v, limiter::Limits* out) {
    py::gil_scoped_acquire gil;
    const py::object answer = f(kuka_array(q), kuka_array(v));
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(answer);
    if (!a || a.ndim() != 2 || a.shape(0) != kAxes || (a.shape(1) != 3 && a.shape(1) != 4))
      throw std::invalid_argument("bounds: expected 7 rows (A1..A6, E1) of velocity, accel, jerk or of velocity, "
                                  "accel_pos, accel_neg, jerk, got " +
                                  py::repr(answer).cast<std::string>());
    const bool both = a.shape(1) == 4;
    for (int i = 0; i < kAxes; ++i)
      out->axis[i] = {a.at(i, 0), a.at(i, 1), a.at(i, both ? 2 : 1), a.at(i, both ? 3 : 2)};
  };
}

// `bounds`: a --bounds name, or a callable (then spec.bounds is unused).
std::unique_ptr<planner::FunctionBounds> take_bounds(const py::object& bounds, ClosedLoopSpec* spec) {
  if (py::isinstance<py::str>(bounds)) {
    spec->bounds = app::parse_bounds(bounds.cast<std::string>());
    return nullptr;
  }
  if (!PyCallable_Check(bounds.ptr()))
    throw std::invalid_argument("--bounds: expected oracle, artificial, real or a callable f(q, v), got " +
                                py::repr(bounds).cast<std::string>());
  if (!app::plans_from_limits(spec->planner))
    throw std::invalid_argument(std::string("--bounds: a callable gives limits, which safe-brake, ceres-horizon and "
                                            "follow plan from; ") + app::to_string(spec->planner) +
                                " takes next-sample bounds (oracle, artificial or real)");
  return std::make_unique<planner::FunctionBounds>(python_bounds(bounds.cast<py::function>()));
}

// The motion and the planner's options, as `twin plan` takes them; the tool and
// the truth are the Robot's.
struct LoopOptions {
  std::string joints = "A1", pose = "transp";
  std::vector<double> start, target, start_pose;
  std::string planner = "safe-brake";
  double margin = 0.975;
  std::optional<double> jerk_weight;
  std::string robot_urdf;
};

ClosedLoopSpec loop_spec(const Robot& r, const LoopOptions& o) {
  ClosedLoopSpec spec;
  spec.motion = motion_spec(r, o.joints, o.pose, o.start, o.target, o.start_pose);
  spec.planner = app::parse_planner(o.planner);
  spec.margin = o.margin;
  if (o.jerk_weight) spec.jerk_weight = *o.jerk_weight;
  spec.robot_urdf = o.robot_urdf;
  return spec;
}

std::shared_ptr<Run> plan(const Robot& r, const std::string& joints, const std::string& pose, std::vector<double> start,
                          std::vector<double> target, std::vector<double> start_pose, const std::string& planner,
                          const py::object& bounds, const std::string& model, const std::string& data, double margin,
                          std::optional<double> jerk_weight, double jitter, int latency, bool monitor, double q2,
                          const std::string& thesis_options, const std::string& robot_urdf, std::uint64_t seed,
                          const std::string& trace, const std::string& recording) {
  ClosedLoopSpec spec = loop_spec(r, {joints, pose, std::move(start), std::move(target), std::move(start_pose), planner,
                                      margin, jerk_weight, robot_urdf});
  spec.model_dir = model;
  spec.data = data;
  spec.rsi.monitor_jitter = jitter;
  spec.rsi.latency_cycles = latency;
  spec.rsi.monitor = monitor;
  spec.q2 = q2;
  spec.thesis_options = thesis_options;
  spec.motion.seed = seed;
  const std::unique_ptr<planner::FunctionBounds> own = take_bounds(bounds, &spec);
  app::ClosedLoopResult result;
  {
    // The callable takes the GIL back for its calls; the twin needs none.
    py::gil_scoped_release release;
    app::validate(spec, *r.description);
    if (!own) closed_loop::require_models(spec);
    result = app::run_closed_loop(*r.description, spec, own.get());
  }
  if (own) own->rethrow_error();
  app::require_bounds_held(result.bounds_error);  // as twin plan: a broken model, nothing written
  if (!trace.empty()) closed_loop::write_trace(trace, result, spec.motion);
  if (!recording.empty()) closed_loop::write_run_recording(recording, result, spec.motion);
  return make_run(std::move(result), spec.motion.joints);
}

// A planner stepped from Python, its bounds a callable's: what the loop's
// StreamingPlanner does each cycle, without the twin.
class PyPlanner {
 public:
  PyPlanner(const Robot& r, const py::function& bounds, LoopOptions o)
      : robot_(r), options_(std::move(o)), spec_(loop_spec(robot_, options_)), callable_(bounds) {
    bounds_ = take_bounds(callable_, &spec_);
    app::make_planner(spec_, robot_.description.get());  // its options refused here, not at begin
  }

  // start, target per moving joint (KUKA units; empty: the pose table's), as `twin plan` takes them.
  std::string begin(std::vector<double> start, std::vector<double> target, std::vector<double> start_pose) {
    LoopOptions o = options_;
    o.start = std::move(start), o.target = std::move(target), o.start_pose = std::move(start_pose);
    ClosedLoopSpec spec = loop_spec(robot_, o);
    app::PlannedMotion motion;  // start and target alone: what a sensor client without the twin knows
    sim::validate(*robot_.description, spec.motion, &motion.start, &motion.target);
    plan_.reset();  // before the source it plans from: a motion's failure is its own
    bounds_ = std::make_unique<planner::FunctionBounds>(python_bounds(callable_));
    plan_ = std::make_unique<app::StreamingPlanner>(models::load_learner_robot(spec.robot_urdf), spec,
                                                    std::move(motion), bounds_.get());
    bounds_->rethrow_error();
    return planner::to_string(plan_->result());
  }

  // One 4 ms cycle: (status, state).
  py::tuple step() {
    const app::StreamingPlanner& plan = begun("step");
    JointVector command;
    const planner::Result result = plan_->step(&command);
    bounds_->rethrow_error();
    return py::make_tuple(planner::to_string(result), state_of(plan));
  }

  py::array_t<double> state() const { return state_of(begun("state")); }
  std::string result() const { return plan_ ? planner::to_string(plan_->result()) : "not begun"; }
  int cycles() const { return plan_ ? static_cast<int>(plan_->cycle_us().size()) : 0; }
  long bounds_calls() const { return bounds_->calls(); }
  const char* name() const { return app::to_string(spec_.planner); }

 private:
  const app::StreamingPlanner& begun(const char* what) const {
    if (!plan_) throw std::runtime_error(std::string("Planner.") + what + ": no motion yet: begin() first");
    return *plan_;
  }
  // 7 rows (A1..E1) of q, v, a, j, KUKA units: a copy, since the next step changes it.
  static py::array_t<double> state_of(const app::StreamingPlanner& plan) {
    py::array_t<double> out({kAxes, 4});
    const planner::State& s = plan.state();
    for (int i = 0; i < kAxes; ++i) {
      const double u = models::kuka_per_si(i);
      const double row[] = {models::to_kuka(i, s[i].q), s[i].v * u, s[i].a * u, s[i].j * u};
      for (int c = 0; c < 4; ++c) out.mutable_at(i, c) = row[c];
    }
    return out;
  }

  Robot robot_;
  LoopOptions options_;
  ClosedLoopSpec spec_;
  py::function callable_;
  std::unique_ptr<planner::FunctionBounds> bounds_;
  std::unique_ptr<app::StreamingPlanner> plan_;
};

}  // namespace

void bind_closed_loop(py::module_& m) {
  py::class_<Run, std::shared_ptr<Run>>(m, "PlanRun",
                                        "A closed-loop run: its summary (the dict `twin plan --json` prints) and its "
                                        "trace (`twin plan --trace`'s columns). Arrays are read-only views, KUKA units.")
      .def_property_readonly("summary", [](const Run& run) { return summary_dict(run); })
      .def_property_readonly("trace", &trace_dict,
                             "t (rows), q, v, a, j, q_measured, v_bound, a_upper, a_lower, j_bound, target (rows x "
                             "joints: the command, its differences and the true limits there), stop and braking (masks)")
      .def_property_readonly("joints", [](const Run& run) {
        std::vector<std::string> names;
        for (int axis : run.axes) names.push_back(models::axis_name(axis));
        return names;
      }, "the trace's columns, the moving axes")
      .def_property_readonly("time", [](py::object self) { return view(self.cast<const Run&>().result.time, self); },
                             "s, each planner cycle's controller time")
      .def_property_readonly("positions", [](py::object self) {
        const Run& run = self.cast<const Run&>();
        return view(run.positions.data(), run.result.positions.size(), kAxes, kAxes, self);
      }, "measured every cycle, a stop's braking and the settling included: cycles x 7, deg (E1 mm)")
      .def_property_readonly("cycle_us", [](py::object self) { return view(self.cast<const Run&>().result.cycle_us, self); },
                             "each planner step's time (bounds included), us")
      .def("__repr__", [](const Run& run) {
        return "<PlanRun " + std::string(run.result.reached ? "reached" : "not reached") + ", " +
               std::to_string(run.result.stops.size()) + " stops, " + std::to_string(run.result.cycles) + " cycles>";
      });

  m.def("plan", &plan, py::arg("robot"), py::arg("joints") = "A1", py::arg("pose") = "transp",
        py::arg("start") = std::vector<double>{}, py::arg("target") = std::vector<double>{},
        py::arg("start_pose") = std::vector<double>{}, py::arg("planner") = "safe-brake", py::arg("bounds") = "real",
        py::arg("model") = ClosedLoopSpec().model_dir, py::arg("data") = "", py::arg("margin") = ClosedLoopSpec().margin,
        py::arg("jerk_weight") = py::none(), py::arg("jitter") = sim::RsiModeOptions().monitor_jitter,
        py::arg("latency") = sim::RsiModeOptions().latency_cycles, py::arg("monitor") = true, py::arg("q2") = 0.0,
        py::arg("thesis_options") = "", py::arg("robot_urdf") = "", py::arg("seed") = 1, py::arg("trace") = "",
        py::arg("recording") = "",
        "One motion in closed loop, as `twin plan`: the planner streams into the emulated KR C4 in RSI correction "
        "mode, against the Robot's truth (its Limiter and monitor). bounds: oracle, artificial, real (the learned "
        "models in model=, which `twin train` makes), or a callable f(q, v) -> 7 x 3 (velocity, accel, jerk) or "
        "7 x 4 (velocity, accel_pos, accel_neg, jerk) limits, KUKA units, for safe-brake, ceres-horizon and follow. "
        "trace, recording: files to write as `twin plan --trace`, `--recording` do. The GIL is released while "
        "the loop runs.");

  py::class_<PyPlanner>(m, "Planner",
                        "A planner (safe-brake, ceres-horizon or follow) stepped cycle by cycle from Python, its "
                        "bounds a callable f(q, v) as plan() takes one; no twin, no controller: plan(bounds=f) runs it "
                        "against those.")
      .def(py::init([](const Robot& r, const std::string& planner, const py::function& bounds, const std::string& joints,
                       const std::string& pose, double margin, std::optional<double> jerk_weight,
                       const std::string& robot_urdf) {
             LoopOptions o;
             o.joints = joints, o.pose = pose, o.planner = planner, o.margin = margin, o.jerk_weight = jerk_weight;
             o.robot_urdf = robot_urdf;
             return std::make_unique<PyPlanner>(r, bounds, o);
           }),
           py::arg("robot"), py::arg("planner") = "safe-brake", py::arg("bounds"), py::arg("joints") = "A1",
           py::arg("pose") = "transp", py::arg("margin") = ClosedLoopSpec().margin, py::arg("jerk_weight") = py::none(),
           py::arg("robot_urdf") = "")
      .def("begin", &PyPlanner::begin, py::arg("start") = std::vector<double>{}, py::arg("target") = std::vector<double>{},
           py::arg("start_pose") = std::vector<double>{},
           "A motion: start, target per moving joint (deg, E1 mm; empty: the pose table's). Returns the status.")
      .def("step", &PyPlanner::step,
           "One 4 ms cycle: (status, state), state 7 rows (A1..E1) of q, v, a, j, KUKA units. status: working, "
           "finished, infeasible, invalid input or bounds source failed; once not working the state stays.")
      .def_property_readonly("state", &PyPlanner::state)
      .def_property_readonly("result", &PyPlanner::result)
      .def_property_readonly("cycles", &PyPlanner::cycles)
      .def_property_readonly("bounds_calls", &PyPlanner::bounds_calls, "how often the callable was asked")
      .def_property_readonly("name", &PyPlanner::name);
}

}  // namespace twin::python
