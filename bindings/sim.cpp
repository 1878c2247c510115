// Bindings of the MuJoCo layer: adapter, robot state, monitors, force sources and the runner.
#include <pybind11/stl.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "common.hpp"
#include "screwsim/sim/adapter.hpp"
#include "screwsim/sim/monitor.hpp"
#include "screwsim/sim/runner.hpp"
#include "screwsim/sim/sensor_model.hpp"

namespace screwsim::bind {

namespace {

template <typename Derived>
py::array_t<double> to_numpy(const Eigen::MatrixBase<Derived>& x) {
  if (Derived::ColsAtCompileTime == 1) {
    py::array_t<double> a(x.rows());
    for (Eigen::Index i = 0; i < x.rows(); ++i) a.mutable_at(i) = x(i, 0);
    return a;
  }
  py::array_t<double> a({x.rows(), x.cols()});
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < x.cols(); ++j) a.mutable_at(i, j) = x(i, j);
  return a;
}

const char* reason_name(ExitReason r) {
  switch (r) {
    case ExitReason::kRunning: return "running";
    case ExitReason::kMonitor: return "monitor";
    case ExitReason::kDuration: return "duration";
    case ExitReason::kDiverged: return "diverged";
  }
  return "?";
}

// Holds the Python model/data (and whatever the C++ side points into) alive.
struct PyRunner {
  py::object model, data;
  std::unique_ptr<Runner> runner;
  std::vector<py::object> sources;
  std::vector<py::object> phase_keep;  // controller and monitors of the current phase

  std::vector<Monitor*> monitors_from(const py::list& monitors) {
    std::vector<Monitor*> out;
    for (const py::handle& h : monitors) {
      if (!py::isinstance<Monitor>(h)) throw py::type_error("monitors must be screwsim Monitor objects");
      out.push_back(h.cast<Monitor*>());
    }
    return out;
  }
};

// ---- sensor model configuration: a dict with the C++ field names (sensor_model.hpp) ----------
const char* const kSensorKeys[] = {"noise_std",  "bias",    "drift_density", "drift_time_constant",
                                   "resolution", "cutoff_hz", "latency",     "dropout",
                                   "q_noise_std", "qd_noise_std"};

double as_number(const char* name, const py::handle& v) {
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v) ||
                                        py::hasattr(v, "__float__")))
    throw py::type_error(std::string(name) + " must be a number");
  return v.cast<double>();
}

SensorParams sensor_params_from(const py::dict& config) {
  SensorParams p;
  for (const auto& item : config) {
    const std::string key = py::str(item.first);
    const py::handle v = item.second;
    if (key == "noise_std") p.noise_std = as_vec<6>("noise_std", v);
    else if (key == "bias") p.bias = as_vec<6>("bias", v);
    else if (key == "drift_density") p.drift_density = as_vec<6>("drift_density", v);
    else if (key == "drift_time_constant") p.drift_time_constant = as_number("drift_time_constant", v);
    else if (key == "resolution") p.resolution = as_vec<6>("resolution", v);
    else if (key == "cutoff_hz") p.cutoff_hz = as_number("cutoff_hz", v);
    else if (key == "latency") p.latency = as_number("latency", v);
    else if (key == "dropout") p.dropout = as_number("dropout", v);
    else if (key == "q_noise_std") p.q_noise_std = as_vec<7>("q_noise_std", v);
    else if (key == "qd_noise_std") p.qd_noise_std = as_vec<7>("qd_noise_std", v);
    else {
      std::string known;
      for (const char* k : kSensorKeys) known += std::string(known.empty() ? "" : ", ") + "'" + k + "'";
      throw py::value_error("unknown sensor parameter '" + key + "'; known: " + known);
    }
  }
  return p;
}

py::dict sensor_params_to(const SensorParams& p) {
  py::dict d;
  d["noise_std"] = to_numpy(p.noise_std);
  d["bias"] = to_numpy(p.bias);
  d["drift_density"] = to_numpy(p.drift_density);
  d["drift_time_constant"] = p.drift_time_constant;
  d["resolution"] = to_numpy(p.resolution);
  d["cutoff_hz"] = p.cutoff_hz;
  d["latency"] = p.latency;
  d["dropout"] = p.dropout;
  d["q_noise_std"] = to_numpy(p.q_noise_std);
  d["qd_noise_std"] = to_numpy(p.qd_noise_std);
  return d;
}

std::uint64_t as_seed(const py::handle& seed) {
  if (py::isinstance<py::bool_>(seed) || !py::isinstance<py::int_>(seed))
    throw py::type_error("seed must be an integer");
  const py::int_ i = py::reinterpret_borrow<py::int_>(seed);
  if (i < py::int_(0) || i > py::int_(py::cast(std::numeric_limits<std::uint64_t>::max())))
    throw py::value_error("seed must be an integer in [0, 2**64 - 1], got " + std::string(py::str(seed)));
  return i.cast<std::uint64_t>();
}

// Rethrow the model's std::invalid_argument as ValueError with the same text.
template <typename F>
void configure_sensor(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

PhaseOptions options(double duration, int log_every) {
  if (!std::isfinite(duration) || duration <= 0.0)
    throw py::value_error("duration must be a finite number > 0, got " + std::to_string(duration));
  if (log_every < 1) throw py::value_error("log_every must be an integer >= 1, got " + std::to_string(log_every));
  PhaseOptions o;
  o.duration = duration;
  o.log_every = log_every;
  return o;
}

}  // namespace

void bind_sim(py::module_& m) {
  py::class_<RobotState>(m, "RobotState", "What a controller knows at one tick (see robot_state.hpp).")
      .def_readonly("time", &RobotState::time)
      .def_property_readonly("q", [](const RobotState& s) { return to_numpy(s.q); })
      .def_property_readonly("qd", [](const RobotState& s) { return to_numpy(s.qd); })
      .def_property_readonly("M", [](const RobotState& s) { return to_numpy(s.M); })
      .def_property_readonly("bias", [](const RobotState& s) { return to_numpy(s.bias); })
      .def_property_readonly("q_min", [](const RobotState& s) { return to_numpy(s.q_min); })
      .def_property_readonly("q_max", [](const RobotState& s) { return to_numpy(s.q_max); })
      .def_property_readonly("tau_max", [](const RobotState& s) { return to_numpy(s.tau_max); })
      .def_property_readonly("p_WP", [](const RobotState& s) { return to_numpy(s.p_WP); })
      .def_property_readonly("R_WP", [](const RobotState& s) { return to_numpy(s.R_WP); })
      .def_property_readonly("J_WP", [](const RobotState& s) { return to_numpy(s.J_WP); })
      .def_property_readonly("Jdot_qd_WP", [](const RobotState& s) { return to_numpy(s.Jdot_qd_WP); })
      .def_property_readonly("V_WP", [](const RobotState& s) { return to_numpy(s.V_WP); })
      .def_property_readonly("p_WA", [](const RobotState& s) { return to_numpy(s.p_WA); })
      .def_property_readonly("R_WA", [](const RobotState& s) { return to_numpy(s.R_WA); })
      .def_property_readonly("F_raw_A", [](const RobotState& s) { return to_numpy(s.F_raw_A); })
      .def_property_readonly("F_ext_A", [](const RobotState& s) { return to_numpy(s.F_ext_A); })
      .def_property_readonly("F_ext_P_W", [](const RobotState& s) { return to_numpy(s.F_ext_P_W); });

  py::class_<MujocoAdapter>(m, "MujocoAdapter",
                            "Reads a RobotState from MjData (the only layer that reads MuJoCo).")
      .def(py::init([](const py::object& model) { return new MujocoAdapter(model_ptr(model)); }),
           py::arg("model"), py::keep_alive<1, 2>())
      .def_property(
          "control_point", [](const MujocoAdapter& a) { return to_numpy(a.control_point()); },
          [](MujocoAdapter& a, const py::object& p) { a.set_control_point(as_vec<3>("control_point", p)); },
          "Control point {p}: offset from the tip site in the tip frame {t} (m), shape (3,).")
      .def_property(
          "wrench_offset", [](const MujocoAdapter& a) { return to_numpy(a.wrench_offset()); },
          [](MujocoAdapter& a, const py::object& w) {
            const Vector6 F = as_vec<6>("wrench_offset", w);
            if (!F.allFinite()) throw std::invalid_argument("wrench_offset must be finite");
            a.set_wrench_offset(F);
          },
          "Tare of the F/T signal in {a} (N, N m), shape (6,): subtracted from the compensated "
          "wrench rho_a that controllers and monitors see; zero by default.")
      .def_property_readonly("tool_mass", [](const MujocoAdapter& a) { return a.tool_gravity().mass; })
      .def_property_readonly("tool_com_A", [](const MujocoAdapter& a) { return to_numpy(a.tool_gravity().com_A); })
      .def("read",
           [](MujocoAdapter& a, const py::object& model, const py::object& data) {
             RobotState s;
             a.read(model_ptr(model), data_ptr(data), s);
             return s;
           },
           py::arg("model"), py::arg("data"),
           "RobotState from data (needs its position and velocity stages, e.g. after mj_step1).");

  py::class_<Monitor>(m, "Monitor", "Ends a phase when its condition holds.")
      .def_property_readonly("label", &Monitor::label);
  py::enum_<WrenchSignal>(m, "WrenchSignal")
      .value("SENSOR", WrenchSignal::kSensor)
      .value("CONTROL_POINT_WORLD", WrenchSignal::kControlPointW);
  py::class_<WrenchThresholdMonitor, Monitor>(m, "WrenchThresholdMonitor")
      .def(py::init<std::string, WrenchSignal, int, double, bool, int>(), py::kw_only(), py::arg("label"),
           py::arg("signal"), py::arg("component"), py::arg("threshold"), py::arg("above") = true,
           py::arg("hold_ticks") = 1,
           "component: 0..5 of the wrench, -1 |force|, -2 |torque|; triggers after hold_ticks ticks.");
  py::class_<JointLimitMonitor, Monitor>(m, "JointLimitMonitor")
      .def(py::init<std::string, double>(), py::kw_only(), py::arg("label"), py::arg("margin"));
  py::class_<JointVelocityMonitor, Monitor>(m, "JointVelocityMonitor")
      .def(py::init([](std::string label, const py::object& limits) {
             return new JointVelocityMonitor(std::move(label), as_vec<7>("limits", limits));
           }),
           py::kw_only(), py::arg("label"), py::arg("limits"),
           "Triggers when any |qd_i| (measured) exceeds limits_i (rad/s).");
  py::class_<TravelMonitor, Monitor>(m, "TravelMonitor")
      .def(py::init([](std::string label, const py::object& direction, double distance) {
             return new TravelMonitor(std::move(label), as_vec<3>("direction", direction), distance);
           }),
           py::kw_only(), py::arg("label"), py::arg("direction"), py::arg("distance"));

  py::class_<ForceDirectionMonitor, Monitor>(m, "ForceDirectionMonitor",
                                             "Edge detector: the contact force on the tool turns by > angle.")
      .def(py::init([](std::string label, double angle, double min_force, double cutoff_hz, int settle_ticks,
                       int hold_ticks, const py::object& reference, double dt) {
             return new ForceDirectionMonitor(std::move(label), angle, min_force, cutoff_hz, settle_ticks,
                                              hold_ticks, as_vec<3>("reference", reference), dt);
           }),
           py::kw_only(), py::arg("label"), py::arg("angle"), py::arg("min_force") = 0.3,
           py::arg("cutoff_hz") = 50.0, py::arg("settle_ticks") = 50, py::arg("hold_ticks") = 3,
           py::arg("reference") = py::make_tuple(0.0, 0.0, 0.0), py::arg("dt") = 1e-3)
      .def_property_readonly("reference", [](const ForceDirectionMonitor& mon) { return to_numpy(mon.reference()); })
      .def_property_readonly("current_angle", &ForceDirectionMonitor::current_angle)
      .def_property_readonly("filtered_force",
                             [](const ForceDirectionMonitor& mon) { return to_numpy(mon.filtered_force()); });
  py::class_<ForceTiltMonitor, Monitor>(m, "ForceTiltMonitor",
                                        "Edge detector: the contact force leans towards `toward` by > angle.")
      .def(py::init([](std::string label, const py::object& toward, double angle, double min_force, double cutoff_hz,
                       int hold_ticks, double dt) {
             return new ForceTiltMonitor(std::move(label), as_vec<3>("toward", toward), angle, min_force, cutoff_hz,
                                         hold_ticks, dt);
           }),
           py::kw_only(), py::arg("label"), py::arg("toward"), py::arg("angle"), py::arg("min_force") = 0.3,
           py::arg("cutoff_hz") = 50.0, py::arg("hold_ticks") = 3, py::arg("dt") = 1e-3)
      .def_property_readonly("current_tilt", &ForceTiltMonitor::current_tilt);
  py::class_<ContactLossMonitor, Monitor>(m, "ContactLossMonitor")
      .def(py::init<std::string, double, double, int, int, double>(), py::kw_only(), py::arg("label"),
           py::arg("threshold"), py::arg("cutoff_hz") = 50.0, py::arg("settle_ticks") = 20,
           py::arg("hold_ticks") = 5, py::arg("dt") = 1e-3);

  py::class_<ForceSource>(m, "ForceSource", "Adds generalized forces inside every physics step.");
  py::class_<BodyWrenchSource, ForceSource>(m, "BodyWrenchSource")
      .def(py::init([](const py::object& model, int body, const py::object& force, const py::object& torque,
                       const py::object& point) {
             return new BodyWrenchSource(model_ptr(model), body, as_vec<3>("force", force),
                                         as_vec<3>("torque", torque), as_vec<3>("point", point));
           }),
           py::kw_only(), py::arg("model"), py::arg("body"), py::arg("force"), py::arg("torque"),
           py::arg("point"), py::keep_alive<1, 2>(),
           "Constant wrench on `body`: force, torque in {w}; force applied at `point` (body frame).");

  py::class_<PhaseOutcome>(m, "PhaseOutcome")
      .def_property_readonly("reason", [](const PhaseOutcome& o) { return reason_name(o.reason); })
      .def_readonly("monitor", &PhaseOutcome::monitor)
      .def_readonly("label", &PhaseOutcome::label)
      .def_readonly("detail", &PhaseOutcome::detail)
      .def_readonly("ticks", &PhaseOutcome::ticks)
      .def_readonly("t_start", &PhaseOutcome::t_start)
      .def_readonly("t_end", &PhaseOutcome::t_end)
      .def("__repr__", [](const PhaseOutcome& o) {
        return "PhaseOutcome(reason='" + std::string(reason_name(o.reason)) + "', label='" + o.label +
               "', ticks=" + std::to_string(o.ticks) + ", t_end=" + std::to_string(o.t_end) + ")";
      });

  py::class_<SensorModel>(m, "SensorModel", R"doc(Sensor faults on the F/T and encoder signals
(sensor_model.hpp), on its own, for tests and studies without MuJoCo.

SensorModel(config, sample_period, seed): config is a dict with any of the keys noise_std (6,),
bias (6,), drift_density (6,), drift_time_constant, resolution (6,), cutoff_hz, latency (s),
dropout, q_noise_std (7,), qd_noise_std (7,) (SI; missing keys: off).)doc")
      .def(py::init([](const py::dict& config, double sample_period, const py::object& seed) {
             auto* model = new SensorModel;
             const SensorParams p = sensor_params_from(config);
             const std::uint64_t sd = as_seed(seed);
             configure_sensor([&] { model->configure(p, sample_period, sd); });
             return model;
           }),
           py::arg("config"), py::arg("sample_period"), py::arg("seed"))
      .def_property_readonly("config", [](const SensorModel& s) { return sensor_params_to(s.params()); })
      .def_property_readonly("sample_period", &SensorModel::sample_period)
      .def_property_readonly("seed", &SensorModel::seed)
      .def_property_readonly("ft_active", &SensorModel::ft_active)
      .def_property_readonly("encoder_active", &SensorModel::encoder_active)
      .def_property_readonly("latency_ticks", &SensorModel::latency_ticks)
      .def_property_readonly("samples", &SensorModel::samples)
      .def_property_readonly("drift", [](const SensorModel& s) { return to_numpy(s.drift()); })
      .def_property_readonly("last_dropped", &SensorModel::last_dropped)
      .def("restart", &SensorModel::restart, "Back to the first sample (same seed).")
      .def(
          "sample",
          [](SensorModel& s, const py::object& w) { return to_numpy(s.sample_wrench(as_vec<6>("wrench", w))); },
          py::arg("wrench"), "One F/T sample: the true raw reading (6,) in, the sensor's output (6,) out.")
      .def(
          "sample_batch",
          [](SensorModel& s, const py::object& obj) {
            ArrayD a = to_array("wrenches", obj);
            if (a.ndim() != 2 || a.shape(1) != 6)
              throw py::value_error("wrenches must have shape (n, 6), got " + shape_str(a));
            if (!all_finite(a.data(), a.size())) throw py::value_error("wrenches must be finite");
            const py::ssize_t n = a.shape(0);
            py::array_t<double> out({n, static_cast<py::ssize_t>(6)});
            const double* in = a.data();
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (py::ssize_t k = 0; k < n; ++k)
                Eigen::Map<Vector6>(o + 6 * k) = s.sample_wrench(Eigen::Map<const Vector6>(in + 6 * k));
            }
            return out;
          },
          py::arg("wrenches"), "n consecutive F/T samples: (n, 6) in, (n, 6) out.")
      .def(
          "sample_joints",
          [](SensorModel& s, long n) {
            if (n < 1) throw py::value_error("n must be >= 1, got " + std::to_string(n));
            py::array_t<double> dq({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(kArmDof)});
            py::array_t<double> dqd({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(kArmDof)});
            for (long k = 0; k < n; ++k) {
              s.sample_joints();
              std::copy(s.joint_error_q().data(), s.joint_error_q().data() + kArmDof, dq.mutable_data() + kArmDof * k);
              std::copy(s.joint_error_qd().data(), s.joint_error_qd().data() + kArmDof, dqd.mutable_data() + kArmDof * k);
            }
            return py::make_tuple(dq, dqd);
          },
          py::arg("n") = 1, "n encoder samples: the errors (dq (n, 7), dqd (n, 7)) added to q and qd.");

  m.attr("LOG_COLUMNS") = py::cast(log_column_names());

  m.def(
      "step_bare",
      [](const py::object& model, const py::object& data, long n) {
        if (n < 0) throw py::value_error("n must be >= 0, got " + std::to_string(n));
        const mjModel* mp = model_ptr(model);
        mjData* dp = data_ptr(data);
        py::gil_scoped_release release;
        for (long i = 0; i < n; ++i) mj_step(mp, dp);
      },
      py::arg("model"), py::arg("data"), py::arg("n"),
      "n bare mj_step calls in C with the GIL released (the benchmarks' baseline).");

  py::class_<PyRunner>(m, "Runner", R"doc(The 1 kHz phase loop in C++ (see runner.hpp).

Runner(model, data, control_period=0.001): control_period must be an integer multiple of
model.opt.timestep. Keeps model and data alive.)doc")
      .def(py::init([](const py::object& model, const py::object& data, double control_period) {
             auto r = new PyRunner;
             r->model = model;
             r->data = data;
             r->runner = std::make_unique<Runner>(model_ptr(model), data_ptr(data),
                                                  as_finite("control_period", control_period));
             return r;
           }),
           py::arg("model"), py::arg("data"), py::arg("control_period") = 1e-3)
      .def_property_readonly("substeps", [](const PyRunner& r) { return r.runner->substeps(); })
      .def("set_timestep", [](PyRunner& r, double dt) { r.runner->set_timestep(dt); }, py::arg("timestep"),
           "Change the physics time step between phases (control_period must be a multiple).")
      .def_property_readonly("control_period", [](const PyRunner& r) { return r.runner->control_period(); })
      .def_property(
          "control_point", [](const PyRunner& r) { return to_numpy(r.runner->adapter().control_point()); },
          [](PyRunner& r, const py::object& p) {
            r.runner->adapter().set_control_point(as_vec<3>("control_point", p));
          },
          "Control point {p}: offset from the tip site in the tip frame {t} (m), shape (3,).")
      .def_property_readonly("adapter", [](PyRunner& r) -> MujocoAdapter& { return r.runner->adapter(); },
                             py::return_value_policy::reference_internal)
      .def(
          "set_sensor_model",
          [](PyRunner& r, const py::dict& config, const py::object& seed) {
            const SensorParams p = sensor_params_from(config);
            const std::uint64_t sd = as_seed(seed);
            configure_sensor([&] { r.runner->set_sensor_model(p, sd); });
          },
          py::arg("config"), py::arg("seed"),
          "Sensor faults (see SensorModel) on what controllers and monitors see, sampled every tick.")
      .def("clear_sensor_model", [](PyRunner& r) { r.runner->clear_sensor_model(); },
           "Perfect sensors again (the default).")
      .def_property_readonly("sensor_model", [](PyRunner& r) -> const SensorModel& {
             return r.runner->adapter().sensor_model();
           }, py::return_value_policy::copy, "A copy of the runner's sensor model (its config and state).")
      .def("add_force_source",
           [](PyRunner& r, const py::object& src) {
             if (!py::isinstance<ForceSource>(src)) throw py::type_error("source must be a ForceSource");
             r.sources.push_back(src);
             r.runner->add_force_source(src.cast<ForceSource*>());
           },
           py::arg("source"))
      .def("clear_force_sources",
           [](PyRunner& r) {
             r.runner->clear_force_sources();
             r.sources.clear();
           })
      .def("run",
           [](PyRunner& r, Controller& controller, const py::list& monitors, double duration, int log_every) {
             auto mons = r.monitors_from(monitors);
             const PhaseOptions o = options(duration, log_every);
             PhaseOutcome out;
             {
               py::gil_scoped_release release;
               out = r.runner->run(controller, mons, o);
             }
             return out;
           },
           py::kw_only(), py::arg("controller"), py::arg("monitors") = py::list(), py::arg("duration"),
           py::arg("log_every") = 1, "Run one phase in C++ with the GIL released; returns a PhaseOutcome.")
      .def("begin",
           [](PyRunner& r, const py::object& controller, const py::list& monitors, double duration,
              int log_every) {
             if (!py::isinstance<Controller>(controller)) throw py::type_error("controller must be a Controller");
             auto mons = r.monitors_from(monitors);
             r.phase_keep = {controller, monitors};
             r.runner->begin(*controller.cast<Controller*>(), mons, options(duration, log_every));
           },
           py::kw_only(), py::arg("controller"), py::arg("monitors") = py::list(), py::arg("duration"),
           py::arg("log_every") = 1, "Start a phase to be stepped with tick().")
      .def("tick", [](PyRunner& r) { return r.runner->tick(); },
           "One control tick; False once the phase has ended.")
      .def_property_readonly("outcome", [](const PyRunner& r) { return r.runner->outcome(); })
      .def_property_readonly("state", [](const PyRunner& r) { return r.runner->state(); })
      .def_property_readonly("last_tau", [](const PyRunner& r) { return to_numpy(r.runner->last_tau()); })
      .def_property_readonly(
          "log",
          [](const PyRunner& r) {
            const long n = r.runner->log_rows();
            py::array_t<double> a({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(kLogColumns)});
            std::copy(r.runner->log().begin(), r.runner->log().begin() + n * kLogColumns, a.mutable_data());
            return a;
          },
          "Log of the last phase, shape (rows, len(LOG_COLUMNS)).");
}

}  // namespace screwsim::bind
