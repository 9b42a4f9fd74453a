#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "sim_types.hpp"
#include "twin/limiter/derivation.hpp"
#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/program.hpp"
#include "twin/sim/truth.hpp"

namespace twin::python {

namespace {

models::LoadData tool_from(const py::object& tool) {
  if (py::isinstance<py::str>(tool)) return models::read_load_data(tool.cast<std::string>());
  if (py::isinstance<py::dict>(tool))
    return models::parse_load_data(py::module_::import("json").attr("dumps")(tool).cast<std::string>(), "tool");
  throw std::invalid_argument("tool: expected a load data file (str) or a dict of mass, x, y, z, a, b, c, jx, jy, jz");
}

Robot make_robot(const py::object& tool, const std::optional<double>& payload, double disc_offset,
                 const std::string& truth) {
  Robot r;
  r.description = std::make_shared<const models::RobotDescription>(models::load_default_robot());
  if (!tool.is_none()) r.tool = tool_from(tool);
  if (r.tool && (payload || disc_offset != 0))
    throw std::invalid_argument("--tool and --payload (or --disc-offset) both name the tool: give one");
  if (payload) r.payload_kg = *payload;
  if (r.tool) r.payload_kg = r.tool->mass;
  r.disc_offset_m = disc_offset;
  r.tool_named = r.tool || payload;
  r.truth = sim::parse_truth(truth);
  return r;
}

void derive_axes(const limiter::DerivationOptions& options, Motion* m) {
  const std::vector<models::JointVector>& q = m->recording.position_kuka;
  const size_t n = q.size();
  for (std::vector<double>* out : {&m->v, &m->a, &m->j}) out->assign(n * models::kAxes, 0.0);
  std::vector<double> column(n);
  for (int axis = 0; axis < models::kAxes; ++axis) {
    for (size_t k = 0; k < n; ++k) column[k] = q[k][axis];
    const limiter::Derivatives d = limiter::derive(column, m->recording.meta.dt_s, options);
    for (size_t k = 0; k < n; ++k) {
      m->v[k * models::kAxes + axis] = d.v[k];
      m->a[k * models::kAxes + axis] = d.a[k];
      m->j[k * models::kAxes + axis] = d.j[k];
    }
  }
}

limiter::DerivationOptions derivation(double cutoff_hz, int order) {
  limiter::DerivationOptions o;
  o.cutoff_hz = cutoff_hz;
  o.order = order;
  std::string why;
  if (!o.IsValid(0.004, &why)) throw std::invalid_argument("derivation: " + why);
  return o;
}

std::shared_ptr<Motion> run_ptp(const Robot& r, const std::string& joints, const std::string& pose,
                                std::vector<double> start, std::vector<double> target, std::vector<double> start_pose,
                                double speed, std::uint64_t seed, double encoder_noise, double cutoff_hz, int order) {
  sim::ExperimentSpec spec = motion_spec(r, joints, pose, std::move(start), std::move(target), std::move(start_pose));
  spec.speed_percent = speed;
  spec.seed = seed;
  spec.encoder_noise = encoder_noise;
  const limiter::DerivationOptions o = derivation(cutoff_hz, order);
  auto m = std::make_shared<Motion>();
  sim::ExperimentResult run = sim::run_experiment(*r.description, spec);
  m->recording = std::move(run.recording);
  m->waypoints = {run.start, run.target, run.start};
  m->ptp_end = std::move(run.step_end);
  for (int axis : spec.joints) m->joints.push_back(models::axis_name(axis));
  derive_axes(o, m.get());
  return m;
}

std::shared_ptr<Motion> run_program(const Robot& r, const std::string& path, std::uint64_t seed, double encoder_noise,
                                    double cutoff_hz, int order) {
  if (r.tool_named)
    throw std::invalid_argument(path + ": a program names its own tool (\"tool\" or \"payload\"): give the Robot none");
  const limiter::DerivationOptions o = derivation(cutoff_hz, order);
  const sim::MotionProgram program = sim::read_program(path, *r.description);
  sim::ProgramRun run = sim::run_program(*r.description, program, r.truth, seed, encoder_noise);
  auto m = std::make_shared<Motion>();
  m->recording = std::move(run.recording);
  m->step_end = run.step_end;
  m->ptp_end = std::move(run.step_end);
  m->waypoints.push_back(models::JointVector{});
  for (int i = 0; i < models::kAxes; ++i) m->waypoints.back()[i] = models::from_kuka(i, program.start_kuka[i]);
  for (const sim::ProgramStep& step : program.steps) {
    m->waypoints.push_back(models::JointVector{});
    for (int i = 0; i < models::kAxes; ++i) m->waypoints.back()[i] = models::from_kuka(i, step.target_kuka[i]);
  }
  for (int axis : program.moving_axes()) m->joints.push_back(models::axis_name(axis));
  derive_axes(o, m.get());
  return m;
}

// A view of one of a Motion's samples x 7 buffers.
template <std::vector<double> Motion::*member>
py::array axes_view(py::object self) {
  const Motion& m = self.cast<const Motion&>();
  return view((m.*member).data(), m.recording.position_kuka.size(), models::kAxes, models::kAxes, self);
}

}  // namespace

void bind_sim(py::module_& m) {
  m.attr("axis_names") = std::vector<std::string>{"A1", "A2", "A3", "A4", "A5", "A6", "E1"};
  m.attr("poses") = sim::pose_names();
  m.def("grid_payloads", [](const std::string& pose) {
    const std::vector<double>& payloads = sim::grid_payloads(pose);
    if (payloads.empty()) throw std::invalid_argument("--pose: unknown pose \"" + pose + "\" (expected transp, shorter, conf1 or conf2)");
    return payloads;
  }, py::arg("pose"), "Thesis table 2-7: the payloads (kg) recorded for a pose.");

  py::class_<Motion, std::shared_ptr<Motion>>(m, "Motion",
                                              "A run on the emulated controller as RSI records it: every 4 ms cycle's "
                                              "measured position, and v, a, j by the thesis's derivation (FFD + "
                                              "zero-phase Butterworth). Arrays are read-only views, samples x 7 axes.")
      .def_property_readonly("time", [](py::object self) { return view(self.cast<const Motion&>().recording.time_s, self); },
                             "s from the first sample")
      .def_property_readonly("position", [](py::object self) { return view(self.cast<const Motion&>().recording.position_kuka, self); },
                             "measured position, deg (E1 mm)")
      .def_property_readonly("v", &axes_view<&Motion::v>, "deg/s (E1 mm/s)")
      .def_property_readonly("a", &axes_view<&Motion::a>, "deg/s^2")
      .def_property_readonly("j", &axes_view<&Motion::j>, "deg/s^3")
      .def_readonly("joints", &Motion::joints, "the moving axes")
      .def_readonly("step_end", &Motion::step_end, "a program's samples recorded when each step's rest ended")
      .def_property_readonly("dt", [](const Motion& x) { return x.recording.meta.dt_s; }, "sample time, s")
      .def_property_readonly("payload", [](const Motion& x) { return x.recording.meta.payload_kg; }, "kg")
      .def_property_readonly("pose", [](const Motion& x) { return x.recording.meta.pose; })
      .def("__len__", [](const Motion& x) { return x.recording.time_s.size(); })
      .def("__repr__", [](const Motion& x) {
        return "<Motion " + std::to_string(x.recording.time_s.size()) + " samples, joints " +
               (x.joints.empty() ? std::string("none") : x.joints.front()) + (x.joints.size() > 1 ? ",..." : "") + ">";
      });

  py::class_<Robot>(m, "Robot",
                    "The KR 210 R2700 extra on its track with a tool, in a cell the twin plays. tool: a load data "
                    "file or dict (KUKA's mass, x, y, z, a, b, c, jx, jy, jz); else the thesis's barbell of payload "
                    "kg (default 76). truth: reference, cell:FILE or learned:DIR, as --truth.")
      .def(py::init(&make_robot), py::arg("tool") = py::none(), py::arg("payload") = py::none(),
           py::arg("disc_offset") = 0.0, py::arg("truth") = "reference")
      .def_property_readonly("payload", [](const Robot& r) { return r.payload_kg; }, "kg")
      .def_property_readonly("truth", [](const Robot& r) { return r.truth.key; }, "the truth's key, as recordings name it")
      .def_property_readonly("tool", [](const Robot& r) -> py::object {
        if (!r.tool) return py::none();
        const models::LoadData& t = *r.tool;
        py::dict d;
        d["mass"] = t.mass, d["x"] = t.x, d["y"] = t.y, d["z"] = t.z, d["a"] = t.a, d["b"] = t.b, d["c"] = t.c;
        d["jx"] = t.jx, d["jy"] = t.jy, d["jz"] = t.jz;
        return d;
      }, "the declared load data, or None for the barbell")
      .def("ptp", &run_ptp, py::arg("joints") = "A1", py::arg("pose") = "transp",
           py::arg("start") = std::vector<double>{}, py::arg("target") = std::vector<double>{},
           py::arg("start_pose") = std::vector<double>{}, py::arg("speed") = 100.0, py::arg("seed") = 1,
           py::arg("encoder_noise") = 1e-5, py::arg("cutoff_hz") = 20.0, py::arg("order") = 2,
           py::call_guard<py::gil_scoped_release>(),
           "One PTP start -> target -> start, as `twin record`: joints 'A1' or 'A1,A2'; start/target per moving "
           "joint (default: the pose table's); start_pose all seven axes instead of pose's; speed in %.")
      .def("program", &run_program, py::arg("path"), py::arg("seed") = 1, py::arg("encoder_noise") = 1e-5,
           py::arg("cutoff_hz") = 20.0, py::arg("order") = 2, py::call_guard<py::gil_scoped_release>(),
           "A motion program (JSON: start, tool, steps), as `twin record --program`; the Robot must name no tool.");
}

}  // namespace twin::python
