#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "bindings.hpp"
#include "sim_types.hpp"
#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/learning.hpp"
#include "twin/closed_loop/model_store.hpp"
#include "twin/limiter/limiter.hpp"
#include "twin/sim/truth.hpp"

namespace twin::python {

namespace {

models::Payload declared_payload(const Robot& r) {
  return r.tool ? models::payload_of(*r.tool) : models::barbell_payload(r.payload_kg, r.disc_offset_m);
}

// A state from Python: 7 values, KUKA's units, as the command line takes them.
models::JointVector joint_vector(const std::string& what, const std::vector<double>& values) {
  if (values.size() != models::kAxes)
    throw std::invalid_argument(what + ": expected 7 values (A1..A6, E1), got " + std::to_string(values.size()));
  models::JointVector out;
  for (int i = 0; i < models::kAxes; ++i) out[i] = values[i];
  return out;
}

models::JointVector position_si(const models::JointVector& kuka) {
  models::JointVector out;
  for (int i = 0; i < models::kAxes; ++i) out[i] = models::from_kuka(i, kuka[i]);
  return out;
}

// Velocities and their rates: a scale, no offset (E1's track offset is the position's only).
models::JointVector rate_si(const models::JointVector& kuka) {
  models::JointVector out;
  for (int i = 0; i < models::kAxes; ++i) out[i] = kuka[i] / models::kuka_per_si(i);
  return out;
}

// The four limits of `rows` states, samples x 7 in KUKA units, row by row.
struct LimitRows {
  std::vector<double> velocity, accel_pos, accel_neg, jerk;
  explicit LimitRows(size_t rows) {
    for (std::vector<double>* v : {&velocity, &accel_pos, &accel_neg, &jerk}) v->assign(rows * models::kAxes, 0.0);
  }
  void set(size_t row, const limiter::Limits& l) {
    for (int i = 0; i < models::kAxes; ++i) {
      const double k = models::kuka_per_si(i);
      const size_t at = row * models::kAxes + i;
      velocity[at] = l.axis[i].velocity * k;
      accel_pos[at] = l.axis[i].accel_pos * k;
      accel_neg[at] = l.axis[i].accel_neg * k;
      jerk[at] = l.axis[i].jerk * k;
    }
  }
  // One state's are vectors of 7, a motion's samples x 7.
  py::dict to_python(bool one_state) const {
    py::dict d;
    const auto rows = static_cast<py::ssize_t>(velocity.size() / models::kAxes);
    const auto add = [&](const char* name, const std::vector<double>& values) {
      std::vector<py::ssize_t> shape{models::kAxes};
      if (!one_state) shape = {rows, models::kAxes};
      py::array_t<double> a(shape);
      std::copy(values.begin(), values.end(), a.mutable_data());
      d[name] = a;
    };
    add("velocity", velocity);
    add("accel_pos", accel_pos);
    add("accel_neg", accel_neg);
    add("jerk", jerk);
    return d;
  }
};

// A Limiter as the controller (or the planner) holds it, with what it reads:
// a Truth owns the MuJoCo model the reference Limiter's dynamics point into.
class PyLimiter {
 public:
  PyLimiter(const Robot& robot, const std::optional<std::string>& model, const std::string& robot_urdf)
      : declared_(declared_payload(robot)) {
    sim::TruthSpec spec = robot.truth;
    // A model folder stands for the truth the way `--limiter learned:DIR` does,
    // so it is checked and named in the same words.
    if (model) spec = sim::parse_truth("learned:" + *model, "model");
    sim::set_replay_robot(&spec, robot_urdf, "robot_urdf");
    truth_ = std::make_unique<sim::Truth>(spec, *robot.description, declared_);
  }

  const char* name() const { return truth_->limiter().name(); }
  const std::string& key() const { return truth_->spec().key; }

  void begin_motion(const std::vector<double>& start, const std::vector<double>& target) {
    const models::JointVector s = position_si(joint_vector("start", start));
    const models::JointVector t = position_si(joint_vector("target", target));
    std::lock_guard<std::mutex> lock(mutex_);
    check("begin_motion", truth_->limiter().begin_motion(s, t));
  }

  py::dict limits(const std::vector<double>& q, const std::optional<std::vector<double>>& v,
                  const std::optional<std::vector<double>>& a) {
    limiter::LimiterInput in;
    in.q = position_si(joint_vector("q", q));
    if (v) in.v = rate_si(joint_vector("v", *v));
    if (a) in.a = rate_si(joint_vector("a", *a));
    limiter::Limits out;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      check("limits", truth_->limiter().limits(in, &out));
    }
    LimitRows rows(1);
    rows.set(0, out);
    return rows.to_python(true);
  }

  py::dict along(const Motion& m) {
    const size_t n = m.recording.position_kuka.size();
    if (m.waypoints.size() != m.ptp_end.size() + 1 || m.ptp_end.empty())
      throw std::invalid_argument("along: the motion does not say which PTPs the controller planned");
    check_tool(m.recording.meta);
    LimitRows rows(n);
    {
      py::gil_scoped_release released;
      std::lock_guard<std::mutex> lock(mutex_);
      limiter::Limiter& l = truth_->limiter();
      size_t ptp = 0;
      begin_ptp(m, ptp);
      limiter::LimiterInput in;
      limiter::Limits out;
      for (size_t k = 0; k < n; ++k) {
        // Sample 0 is the rest before the first cycle, so PTP p's samples end at
        // ptp_end[p]; the controller planned the next one before the cycle after.
        if (k > m.ptp_end[ptp] && ptp + 1 < m.ptp_end.size()) {
          begin_ptp(m, ++ptp);
        }
        const double* v = &m.v[k * models::kAxes];
        const double* a = &m.a[k * models::kAxes];
        for (int i = 0; i < models::kAxes; ++i) {
          in.q[i] = models::from_kuka(i, m.recording.position_kuka[k][i]);
          in.v[i] = v[i] / models::kuka_per_si(i);
          in.a[i] = a[i] / models::kuka_per_si(i);
        }
        if (const limiter::Status st = l.limits(in, &out); st != limiter::Status::kOk)
          throw std::runtime_error("along: sample " + std::to_string(k) + " (t = " +
                                   std::to_string(m.recording.time_s[k]) + " s): " + limiter::to_string(st));
        rows.set(k, out);
      }
    }
    return rows.to_python(false);
  }

 private:
  static void check(const char* what, limiter::Status st) {
    if (st != limiter::Status::kOk) throw std::runtime_error(std::string(what) + ": " + limiter::to_string(st));
  }
  // As the controller's PtpMotion: a PTP that moves no axis plans nothing, and
  // the Limiter keeps the motion before it.
  void begin_ptp(const Motion& m, size_t ptp) {
    const models::JointVector& from = m.waypoints[ptp];
    const models::JointVector& to = m.waypoints[ptp + 1];
    bool moves = false;
    for (int i = 0; i < models::kAxes; ++i) moves = moves || std::abs(to[i] - from[i]) > 1e-12;
    if (!moves) return;
    if (const limiter::Status st = truth_->limiter().begin_motion(from, to); st != limiter::Status::kOk)
      throw std::runtime_error("along: begin_motion of PTP " + std::to_string(ptp + 1) + " of " +
                               std::to_string(m.ptp_end.size()) + ": " + limiter::to_string(st));
  }

  // The limits depend on the tool: another's would not be the ones the motion ran under.
  void check_tool(const limiter::RecordingMeta& meta) const {
    const auto near = [](double x, double y) { return std::abs(x - y) <= 1e-9 * std::max(1.0, std::abs(y)); };
    bool same = near(meta.tool_mass_kg, declared_.mass);
    for (int k = 0; k < 3; ++k)
      same = same && near(meta.tool_com_m[k], declared_.com[k]) && near(meta.tool_inertia[k], declared_.thesis_inertia[k]);
    if (same) return;
    char text[200];
    std::snprintf(text, sizeof text,
                  "along: the motion's tool (%g kg) is not the one this Limiter's Robot declares (%g kg): make the "
                  "Limiter from a Robot with the motion's tool",
                  meta.tool_mass_kg, declared_.mass);
    throw std::invalid_argument(text);
  }

  models::Payload declared_;
  std::unique_ptr<sim::Truth> truth_;
  std::mutex mutex_;  // a Limiter has one workspace; along() runs without the GIL
};

// --- train, evaluate: the options of `twin train` / `twin evaluate` as keywords ---

// One keyword: how it sets LearningOptions (or the command's own extra).
struct Keyword {
  const char* name;
  std::function<void(closed_loop::LearningOptions*, py::handle)> set;
  std::function<py::object(const closed_loop::LearningOptions&)> get;  // the default, for the doc
};

using Options = closed_loop::LearningOptions;

template <typename T>
const char* python_type() {
  if constexpr (std::is_same_v<T, std::string>) return "str";
  else if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_integral_v<T>) return "int";
  else return "float";
}

// `field` picks the member of LearningOptions the keyword sets.
template <typename T, typename Field>
Keyword keyword(const char* name, Field field) {
  return {name,
          [name, field](Options* o, py::handle value) {
            try {
              field(*o) = value.cast<T>();
            } catch (const py::cast_error&) {
              throw py::type_error(std::string(name) + ": expected " + python_type<T>() + ", got " +
                                   py::str(value.get_type().attr("__name__")).cast<std::string>());
            }
          },
          [field](const Options& o) {
            Options copy = o;
            return py::cast(static_cast<T>(field(copy)));
          }};
}

const std::vector<Keyword>& learning_keywords() {
  static const std::vector<Keyword> k = {
      keyword<std::string>("data", [](Options& o) -> auto& { return o.data; }),
      keyword<std::string>("model", [](Options& o) -> auto& { return o.model; }),
      keyword<std::string>("joints", [](Options& o) -> auto& { return o.joints; }),
      keyword<std::string>("models", [](Options& o) -> auto& { return o.models; }),
      keyword<double>("alpha", [](Options& o) -> auto& { return o.training.alpha; }),
      keyword<double>("gamma", [](Options& o) -> auto& { return o.training.gamma; }),
      keyword<double>("envelope_alpha", [](Options& o) -> auto& { return o.envelope.alpha; }),
      keyword<double>("envelope_gamma", [](Options& o) -> auto& { return o.envelope.gamma; }),
      keyword<int>("rounds", [](Options& o) -> auto& { return o.training.xgb_rounds; }),
      keyword<double>("calibrate_share", [](Options& o) -> auto& { return o.training.calibrate_share; }),
      keyword<int>("calibrate_folds", [](Options& o) -> auto& { return o.training.calibrate_folds; }),
      keyword<double>("scale_quantile", [](Options& o) -> auto& { return o.training.scale_quantile; }),
      keyword<int>("depth", [](Options& o) -> auto& { return o.training.xgb_depth; }),
      keyword<double>("eta", [](Options& o) -> auto& { return o.training.xgb_eta; }),
      keyword<std::uint64_t>("seed", [](Options& o) -> auto& { return o.training.seed; }),
      keyword<int>("threads", [](Options& o) -> auto& { return o.training.threads; }),
      keyword<bool>("no_payload_transform", [](Options& o) -> auto& { return o.no_transform; }),
      keyword<std::string>("robot_urdf", [](Options& o) -> auto& { return o.robot_urdf; }),
      keyword<bool>("cv_by_payload", [](Options& o) -> auto& { return o.cv_by_payload; }),
      keyword<std::string>("test_data", [](Options& o) -> auto& { return o.test_data; }),
  };
  return k;
}

// A command's keywords: the shared ones but those `without` (which would not
// act there), and its own `extras` (name -> default, replaced by the given value).
struct Parsed {
  closed_loop::LearningOptions options;
  std::map<std::string, py::object> extras;
};

Parsed parse_keywords(const char* command, const py::kwargs& kwargs, const std::vector<std::string>& without,
                      const std::map<std::string, py::object>& extras) {
  Parsed p;
  p.extras = extras;
  for (const auto& [key, value] : kwargs) {
    const std::string name = key.cast<std::string>();
    bool known = false;
    for (const Keyword& k : learning_keywords())
      if (name == k.name && std::find(without.begin(), without.end(), name) == without.end()) {
        k.set(&p.options, value);
        known = true;
      }
    if (auto e = p.extras.find(name); e != p.extras.end()) {
      e->second = py::reinterpret_borrow<py::object>(value);
      known = true;
    }
    if (!known) throw py::type_error(std::string(command) + "() got an unexpected keyword argument '" + name + "'");
  }
  return p;
}

std::string keyword_doc(const std::vector<std::string>& without, const std::map<std::string, py::object>& extras) {
  const closed_loop::LearningOptions d;
  std::string doc;
  for (const Keyword& k : learning_keywords())
    if (std::find(without.begin(), without.end(), k.name) == without.end())
      doc += std::string(doc.empty() ? "" : ", ") + k.name + "=" + py::repr(k.get(d)).cast<std::string>();
  for (const auto& [name, value] : extras) doc += ", " + name + "=" + py::repr(value).cast<std::string>();
  return doc;
}

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

template <typename T>
T extra(const Parsed& p, const char* command, const char* name) {
  const py::object& value = p.extras.at(name);
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(command) + ": " + name + ": expected " + python_type<T>());
  }
}

const std::vector<std::string> kNotTrain = {"test_data"};
// Evaluating trains nothing: the threads would not act, nor --cv's folds.
const std::vector<std::string> kNotEvaluate = {"cv_by_payload", "threads"};
std::map<std::string, py::object> train_extras() { return {{"cv", py::int_(0)}}; }
std::map<std::string, py::object> evaluate_extras() { return {{"predictions", py::str("")}}; }

py::object train(const py::kwargs& kwargs) {
  const Parsed p = parse_keywords("train", kwargs, kNotTrain, train_extras());
  const int folds = extra<int>(p, "train", "cv");
  nlohmann::json out;
  {
    py::gil_scoped_release released;
    out = closed_loop::train_models(p.options, folds);
  }
  return to_python(out);
}

py::object evaluate(const py::kwargs& kwargs) {
  const Parsed p = parse_keywords("evaluate", kwargs, kNotEvaluate, evaluate_extras());
  const std::string predictions = extra<std::string>(p, "evaluate", "predictions");
  nlohmann::json out;
  {
    py::gil_scoped_release released;
    out = closed_loop::evaluate_models(p.options, predictions);
  }
  return to_python(out);
}

py::dict record_grid(const std::string& out, const std::string& joints, std::uint64_t seed, int jobs, bool extended,
                     const Robot* given) {
  const Robot nominal;  // the reference truth, the grid's barbells
  const Robot& robot = given ? *given : nominal;
  if (robot.tool_named && !robot.tool)
    throw std::invalid_argument("record_grid: the grid records its own payloads: give the Robot a tool or no payload");
  closed_loop::GridSummary g;
  {
    py::gil_scoped_release released;
    g = closed_loop::record_grid(out, sim::parse_joints(joints), seed, jobs,
                                 extended ? closed_loop::GridKind::kExtended : closed_loop::GridKind::kThesis,
                                 robot.truth, robot.tool);
  }
  py::dict d;
  d["dir"] = out, d["experiments"] = g.experiments, d["recorded"] = g.recorded;
  d["skipped_existing"] = g.experiments - g.recorded, d["wall_s"] = g.wall_s, d["truth"] = robot.truth.key;
  return d;
}

}  // namespace

void bind_limiter(py::module_& m) {
  py::class_<PyLimiter>(m, "Limiter",
                        "What the KR C4 allows each axis, KUKA units (deg, E1 mm, per s^n). From a Robot: its "
                        "truth's Limiter (the controller's) for the Robot's declared tool; with model=DIR: the "
                        "learned envelopes of a `train` folder, as the planner hosts them (robot_urdf: the learner's "
                        "rigid-body model they were trained with, default the shipped one). A non-ok status of the "
                        "Limiter raises RuntimeError.")
      .def(py::init<const Robot&, const std::optional<std::string>&, const std::string&>(), py::arg("robot"),
           py::arg("model") = py::none(), py::arg("robot_urdf") = "")
      .def_property_readonly("name", &PyLimiter::name, "reference or learned")
      .def_property_readonly("key", &PyLimiter::key, "the truth's key, as recordings name it")
      .def("begin_motion", &PyLimiter::begin_motion, py::arg("start"), py::arg("target"),
           "The PTP about to run, 7 positions each: a learned Limiter's limits() are along it.")
      .def("limits", &PyLimiter::limits, py::arg("q"), py::arg("v") = py::none(), py::arg("a") = py::none(),
           "At one state (7 values each; v, a default 0): {velocity, accel_pos, accel_neg, jerk}, arrays of 7.")
      .def("along", &PyLimiter::along, py::arg("motion"),
           "At every sample of a Motion (its measured q and derived v, a), each of its PTPs begun as the "
           "controller began it: {velocity, accel_pos, accel_neg, jerk}, samples x 7.")
      .def("__repr__", [](const PyLimiter& l) { return std::string("<Limiter ") + l.name() + " " + l.key() + ">"; });

  const closed_loop::LearningOptions defaults;
  m.def("train", &train,
        ("train(**options): `twin train`, the bounds predictors and the envelope of every axis into model; "
         "returns its JSON summary. Options (the command line's, - as _): " +
         keyword_doc(kNotTrain, train_extras()))
            .c_str());
  m.def("evaluate", &evaluate,
        ("evaluate(**options): `twin evaluate`, the saved models' errors (never trains); returns its JSON. "
         "Options: " +
         keyword_doc(kNotEvaluate, evaluate_extras()))
            .c_str());
  m.def("record_grid", &record_grid, py::arg("out"), py::arg("joints") = defaults.joints, py::arg("seed") = 1,
        py::arg("jobs") = closed_loop::default_jobs(), py::arg("extended") = false, py::arg("robot") = py::none(),
        "`twin record-grid`: the thesis grid (or the extended set) of `joints` into out/<AXIS>/, under the "
        "Robot's truth and with its tool (none: the grid's barbell payloads); files already there are kept.");
}

}  // namespace twin::python
