// Bindings of the control laws (pure Eigen, no MuJoCo), plus the tick benchmark.
//
// Every array argument is shape-checked with the exact messages of common.hpp
// ("position.kp must have shape (6,), got (3,)"); the C++ constructors then validate values
// (std::invalid_argument -> ValueError, "position.kp[2] must be finite and >= 0, got -1").
#include <pybind11/stl.h>

#include <chrono>
#include <memory>
#include <vector>

#include "common.hpp"
#include "screwsim/control/check.hpp"
#include "screwsim/control/controller.hpp"
#include "screwsim/control/hybrid.hpp"
#include "screwsim/control/screw_coupling.hpp"
#include "screwsim/sim/adapter.hpp"

namespace screwsim::bind {

namespace {

template <typename Derived>
py::array_t<double> np(const Eigen::MatrixBase<Derived>& x) {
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

// (6,) that may hold +inf (a limit that is off); shape errors as in as_array.
Vector6 as_limit6(const char* name, const py::handle& obj) {
  ArrayD a = to_array(name, obj);
  if (a.ndim() != 1 || a.shape(0) != 6)
    throw py::value_error(std::string(name) + " must have shape (6,), got " + shape_str(a));
  Vector6 v = Eigen::Map<const Vector6>(a.data());
  for (int i = 0; i < 6; ++i)
    if (std::isnan(v[i])) throw py::value_error(std::string(name) + " must not be nan");
  return v;
}

// A (6,) property of a struct S stored in member `field`, named `full_name` in messages.
template <typename C, typename S>
void vec6_property(C& cls, const char* py_name, Vector6 S::*field, const char* full_name, const char* doc,
                   bool allow_inf = false) {
  cls.def_property(
      py_name, [field](const S& s) { return np(s.*field); },
      [field, full_name, allow_inf](S& s, const py::object& v) {
        s.*field = allow_inf ? as_limit6(full_name, v) : as_vec<6>(full_name, v);
      },
      doc);
}

AxisMode mode_from(const py::handle& h, int i) {
  if (py::isinstance<AxisMode>(h)) return h.cast<AxisMode>();
  if (py::isinstance<py::str>(h)) {
    const std::string s = h.cast<std::string>();
    for (AxisMode m : {AxisMode::kPosition, AxisMode::kImpedance, AxisMode::kForce, AxisMode::kAdmittance})
      if (s == axis_mode_name(m)) return m;
    throw py::value_error("modes[" + std::to_string(i) +
                          "] must be 'position', 'impedance', 'force' or 'admittance', got '" + s + "'");
  }
  throw py::type_error("modes[" + std::to_string(i) + "] must be a str or AxisMode");
}

AxisModes modes_from(const py::object& obj) {
  if (py::isinstance<py::str>(obj) || !py::isinstance<py::sequence>(obj))
    throw py::type_error("modes must be a sequence of 6 modes");
  const py::sequence seq = obj.cast<py::sequence>();
  if (seq.size() != 6)
    throw py::value_error("modes must have 6 entries (one per task axis), got " + std::to_string(seq.size()));
  AxisModes m;
  for (int i = 0; i < 6; ++i) m[i] = mode_from(seq[i], i);
  return m;
}

std::array<bool, 6> mask_from(const char* name, const py::object& obj) {
  const Vector6 v = as_vec<6>(name, obj);
  std::array<bool, 6> out;
  for (int i = 0; i < 6; ++i) {
    if (v[i] != 0.0 && v[i] != 1.0)
      throw py::value_error(std::string(name) + " must hold 0/1 (or bools), got " + check::fmt(v[i]) +
                            " at index " + std::to_string(i));
    out[i] = v[i] != 0.0;
  }
  return out;
}

// ticks per second of a loop body, timed with steady_clock; returns ns per call
template <typename F>
double time_ns(long n, F&& body) {
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < n; ++k) body();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n);
}

}  // namespace

void bind_control(py::module_& m) {
  py::class_<Controller>(m, "Controller", "A control law called once per tick (see controller.hpp).")
      .def_property_readonly("name", &Controller::name)
      .def("reset", &Controller::reset, py::arg("state"))
      .def(
          "compute",
          [](Controller& c, const RobotState& s, double dt) {
            Vector7 tau;
            c.compute(s, as_finite("dt", dt), tau);
            py::array_t<double> a(kArmDof);
            std::copy(tau.data(), tau.data() + kArmDof, a.mutable_data());
            return a;
          },
          py::arg("state"), py::arg("dt"), "Joint torques (7,) for this tick.")
      .def("aux", [](const Controller& c) {
        double out[kAuxSize] = {0};
        const int n = c.aux(out);
        py::array_t<double> a(n);
        std::copy(out, out + n, a.mutable_data());
        return a;
      });

  py::class_<JointPDController, Controller>(m, "JointPDController",
                                            "tau = Kp (q_ref - q) - Kd qd + C qd + N")
      .def(py::init([](const py::object& q_ref, const py::object& kp, const py::object& kd) {
             return new JointPDController(as_vec<7>("q_ref", q_ref), as_vec<7>("kp", kp), as_vec<7>("kd", kd));
           }),
           py::kw_only(), py::arg("q_ref"), py::arg("kp"), py::arg("kd"))
      .def_property_readonly("q_ref", [](const JointPDController& c) {
        py::array_t<double> a(kArmDof);
        std::copy(c.q_ref().data(), c.q_ref().data() + kArmDof, a.mutable_data());
        return a;
      });

  py::class_<PoseHoldController, Controller>(m, "PoseHoldController",
                                             "Task-space PD at the control point with null-space damping.")
      .def(py::init([](const py::object& p_ref, const py::object& R_ref, double kp_lin, double kd_lin,
                       double kp_rot, double kd_rot, double d_null) {
             return new PoseHoldController(as_vec<3>("p_ref", p_ref), as_mat<3, 3>("R_ref", R_ref), kp_lin,
                                           kd_lin, kp_rot, kd_rot, d_null);
           }),
           py::kw_only(), py::arg("p_ref"), py::arg("R_ref"), py::arg("kp_lin") = 2000.0,
           py::arg("kd_lin") = 100.0, py::arg("kp_rot") = 200.0, py::arg("kd_rot") = 10.0,
           py::arg("d_null") = 2.0);

  // ---- enums ------------------------------------------------------------------------------
  py::enum_<AxisMode>(m, "AxisMode")
      .value("POSITION", AxisMode::kPosition)
      .value("IMPEDANCE", AxisMode::kImpedance)
      .value("FORCE", AxisMode::kForce)
      .value("ADMITTANCE", AxisMode::kAdmittance);
  py::enum_<OrientationCoordinates>(m, "OrientationCoordinates")
      .value("ROTATION_VECTOR", OrientationCoordinates::kRotationVector)
      .value("EULER_ZYX", OrientationCoordinates::kEulerZYX);
  py::enum_<TaskDynamicsForm>(m, "TaskDynamicsForm")
      .value("OPERATIONAL_SPACE", TaskDynamicsForm::kOperationalSpace)
      .value("PSEUDOINVERSE", TaskDynamicsForm::kPseudoinverse);
  py::enum_<NullSpaceProjector>(m, "NullSpaceProjector")
      .value("DYNAMICALLY_CONSISTENT", NullSpaceProjector::kDynamicallyConsistent)
      .value("PSEUDOINVERSE", NullSpaceProjector::kPseudoinverse);

  // ---- gain structs -------------------------------------------------------------------------
  {
    py::class_<PoseServoGains> c(m, "PoseServoGains", "PID pose servo gains, eq. (1): kp 1/s^2, kv 1/s, ki 1/s^3.");
    c.def(py::init<>());
    vec6_property(c, "kp", &PoseServoGains::kp, "position.kp", "(6,) 1/s^2");
    vec6_property(c, "kv", &PoseServoGains::kv, "position.kv", "(6,) 1/s");
    vec6_property(c, "ki", &PoseServoGains::ki, "position.ki", "(6,) 1/s^3");
    vec6_property(c, "integral_limit", &PoseServoGains::integral_limit, "position.integral_limit",
                  "(6,) m s or rad s, inf = none", true);
  }
  {
    py::class_<ImpedanceParams> c(m, "ImpedanceParams", "Impedance, eq. (2): m_o kg, k_d N s/m, k_s N/m.");
    c.def(py::init<>());
    vec6_property(c, "m_o", &ImpedanceParams::m_o, "impedance.m_o", "(6,) kg or kg m^2");
    vec6_property(c, "k_d", &ImpedanceParams::k_d, "impedance.k_d", "(6,) N s/m or N m s/rad");
    vec6_property(c, "k_s", &ImpedanceParams::k_s, "impedance.k_s", "(6,) N/m or N m/rad");
  }
  {
    py::class_<ForceServoGains> c(m, "ForceServoGains", "Force servo, II-B.1: ki 1/s, kp -, kv 1/s.");
    c.def(py::init<>());
    vec6_property(c, "ki", &ForceServoGains::ki, "force.ki", "(6,) 1/s");
    vec6_property(c, "kp", &ForceServoGains::kp, "force.kp", "(6,) dimensionless");
    vec6_property(c, "kv", &ForceServoGains::kv, "force.kv", "(6,) 1/s, damping along force axes");
    vec6_property(c, "integral_limit", &ForceServoGains::integral_limit, "force.integral_limit",
                  "(6,) N s, inf = none", true);
  }
  {
    py::class_<AdmittanceParams> c(m, "AdmittanceParams", "Admittance, III-B: M_o kg, K_d N s/m, K_s N/m.");
    c.def(py::init<>());
    vec6_property(c, "M_o", &AdmittanceParams::M_o, "admittance.M_o", "(6,) kg or kg m^2");
    vec6_property(c, "K_d", &AdmittanceParams::K_d, "admittance.K_d", "(6,) N s/m or N m s/rad");
    vec6_property(c, "K_s", &AdmittanceParams::K_s, "admittance.K_s", "(6,) N/m or N m/rad");
    c.def("validate", [](const AdmittanceParams& p) { p.validate("admittance."); });
    c.def("damping_ratio", [](const AdmittanceParams& p) {
      Vector6 z;
      for (int i = 0; i < 6; ++i) z[i] = p.damping_ratio(i);
      return np(z);
    }, "K_d / (2 sqrt(M_o K_s)) per axis, shape (6,).");
  }
  py::class_<NullSpaceParams>(m, "NullSpaceParams", "Null-space joint-limit avoidance, III-C.")
      .def(py::init<>())
      .def_readwrite("posture", &NullSpaceParams::posture, "joint-limit potential on/off")
      .def_property("k", [](const NullSpaceParams& p) { return p.k; },
                    [](NullSpaceParams& p, double v) { p.k = v; }, "N m / rad^2")
      .def_property("d", [](const NullSpaceParams& p) { return p.d; },
                    [](NullSpaceParams& p, double v) { p.d = v; }, "N m s / rad")
      .def_readwrite("projector", &NullSpaceParams::projector);

  py::class_<AdmittanceState>(m, "AdmittanceState", "Offset e, e_dot, e_ddot (6,) of the admittance rule.")
      .def(py::init<>())
      .def_property_readonly("e", [](const AdmittanceState& s) { return np(s.e); })
      .def_property_readonly("e_dot", [](const AdmittanceState& s) { return np(s.e_dot); })
      .def_property_readonly("e_ddot", [](const AdmittanceState& s) { return np(s.e_ddot); });
  m.def(
      "admittance_update",
      [](const AdmittanceParams& p, AdmittanceState& s, const py::object& wrench, double dt) {
        p.validate("admittance.");
        const Vector6 f = as_vec<6>("wrench", wrench);
        check::positive("dt", dt);
        for (int i = 0; i < 6; ++i) admittance_update_axis(p, i, f[i], dt, s);
      },
      py::kw_only(), py::arg("params"), py::arg("state"), py::arg("wrench"), py::arg("dt"),
      "Advance the admittance rule M_o edd + K_d ed + K_s e = wrench by dt (trapezoidal rule).");

  // ---- hybrid controller ------------------------------------------------------------------
  py::class_<HybridParams>(m, "HybridParams", "Parameters of the hybrid controller (hybrid.hpp); defaults: paper.")
      .def(py::init<>())
      .def_property(
          "R_WF", [](const HybridParams& p) { return np(p.frame.R_WF); },
          [](HybridParams& p, const py::object& v) { p.frame.R_WF = as_mat<3, 3>("R_WF", v); },
          "(3, 3) orientation of the task frame {f} in {w}")
      .def_property(
          "p_WF", [](const HybridParams& p) { return np(p.frame.p_WoFo_W); },
          [](HybridParams& p, const py::object& v) { p.frame.p_WoFo_W = as_vec<3>("p_WF", v); },
          "(3,) origin of {f} in {w}, m")
      .def_readwrite("frame_at_control_point", &HybridParams::frame_at_control_point)
      .def_property(
          "modes",
          [](const HybridParams& p) {
            py::list l;
            for (AxisMode a : p.modes) l.append(axis_mode_name(a));
            return l;
          },
          [](HybridParams& p, const py::object& v) { p.modes = modes_from(v); },
          "6 of 'position', 'impedance', 'force', 'admittance'")
      .def_readwrite("orientation", &HybridParams::orientation)
      .def_readwrite("dynamics", &HybridParams::dynamics)
      .def_readwrite("position", &HybridParams::position)
      .def_readwrite("impedance", &HybridParams::impedance)
      .def_readwrite("force", &HybridParams::force)
      .def_readwrite("admittance", &HybridParams::admittance)
      .def_readwrite("admittance_uses_estimate", &HybridParams::admittance_uses_estimate)
      .def_property(
          "wrench_feedforward",
          [](const HybridParams& p) {
            Vector6 v;
            for (int i = 0; i < 6; ++i) v[i] = p.wrench_feedforward[i] ? 1.0 : 0.0;
            return np(v);
          },
          [](HybridParams& p, const py::object& v) { p.wrench_feedforward = mask_from("wrench_feedforward", v); },
          "(6,) 0/1: the paper's -J^T rho feed-forward per non-force axis")
      .def_readwrite("force_filter_hz", &HybridParams::force_filter_hz)
      .def_readwrite("screw_pitch", &HybridParams::screw_pitch)
      .def_readwrite("decouple_force_axes", &HybridParams::decouple_force_axes)
      .def_readwrite("null_space", &HybridParams::null_space)
      .def_readwrite("blend_time", &HybridParams::blend_time)
      .def_readwrite("reset_integrals", &HybridParams::reset_integrals)
      .def_readwrite("regularization", &HybridParams::regularization)
      .def_readwrite("saturate", &HybridParams::saturate)
      .def("validate", &HybridParams::validate, "Raise ValueError naming the first bad parameter.");

  py::class_<TaskTrajectory>(m, "TaskTrajectory", "Reference motion of a phase in its task frame (trajectory.hpp).")
      .def(py::init<>())
      .def_property(
          "start_given", [](const TaskTrajectory& t) { return t.start == TaskTrajectory::Start::kGiven; },
          [](TaskTrajectory& t, bool g) { t.start = g ? TaskTrajectory::Start::kGiven : TaskTrajectory::Start::kCurrent; },
          "False: start at the pose of {p} at the phase start; True: at p_0_F, R_0_F")
      .def_property(
          "p_0_F", [](const TaskTrajectory& t) { return np(t.p_0_F); },
          [](TaskTrajectory& t, const py::object& v) { t.p_0_F = as_vec<3>("p_0_F", v); })
      .def_property(
          "R_0_F", [](const TaskTrajectory& t) { return np(t.R_0_F); },
          [](TaskTrajectory& t, const py::object& v) { t.R_0_F = as_mat<3, 3>("R_0_F", v); })
      .def_property(
          "offset", [](const TaskTrajectory& t) { return np(t.offset); },
          [](TaskTrajectory& t, const py::object& v) { t.offset = as_vec<6>("offset", v); })
      .def_property(
          "dp_F", [](const TaskTrajectory& t) { return np(t.dp_F); },
          [](TaskTrajectory& t, const py::object& v) { t.dp_F = as_vec<3>("dp_F", v); })
      .def_property(
          "dr_F", [](const TaskTrajectory& t) { return np(t.dr_F); },
          [](TaskTrajectory& t, const py::object& v) { t.dr_F = as_vec<3>("dr_F", v); })
      .def_readwrite("duration", &TaskTrajectory::duration)
      .def_readwrite("blend", &TaskTrajectory::blend)
      .def_property(
          "force", [](const TaskTrajectory& t) { return np(t.force); },
          [](TaskTrajectory& t, const py::object& v) { t.force = as_vec<6>("force", v); })
      .def_readwrite("force_ramp", &TaskTrajectory::force_ramp)
      .def("validate", [](const TaskTrajectory& t) { t.validate("trajectory."); });

  py::class_<HybridState, std::shared_ptr<HybridState>>(
      m, "HybridState", "Per-trial state shared by consecutive phases (integrals, filter, last torque).")
      .def(py::init<>())
      .def("clear", &HybridState::clear, "Forget everything (a new trial).")
      .def_property_readonly("ticks", [](const HybridState& s) { return s.ticks; })
      .def_property_readonly("pid_integral", [](const HybridState& s) { return np(s.pid.integral); })
      .def_property_readonly("force_integral", [](const HybridState& s) { return np(s.force.integral); })
      .def_property_readonly("admittance_offset", [](const HybridState& s) { return np(s.admittance.e); })
      .def_property_readonly("filtered_wrench_P_W", [](const HybridState& s) { return np(s.filter.y); })
      .def_property_readonly("tau_last", [](const HybridState& s) { return np(s.tau_last); })
      .def_property_readonly("saturated_ticks", [](const HybridState& s) { return s.saturated_ticks; })
      .def_property_readonly("R_WF", [](const HybridState& s) { return np(s.frame.R_WF); })
      .def_property_readonly("p_WF", [](const HybridState& s) { return np(s.frame.p_WoFo_W); })
      .def_property_readonly("p_0_F", [](const HybridState& s) { return np(s.p_0_F); })
      .def_property_readonly("R_0_F", [](const HybridState& s) { return np(s.R_0_F); });

  py::class_<WrenchEstimate>(m, "WrenchEstimate", "A modelled wrench on the tool for admittance axes.");
  py::class_<ConstantWrenchEstimate, WrenchEstimate>(m, "ConstantWrenchEstimate")
      .def(py::init([](const py::object& w) { return new ConstantWrenchEstimate(as_vec<6>("wrench", w)); }),
           py::kw_only(), py::arg("wrench"), "wrench (6,) on the tool in {w}, torque about {p}")
      .def_property(
          "wrench", [](const ConstantWrenchEstimate& e) { return np(e.get()); },
          [](ConstantWrenchEstimate& e, const py::object& w) { e.set(as_vec<6>("wrench", w)); });

  py::class_<HybridController, Controller>(m, "HybridController", "Hybrid task-space controller (hybrid.hpp).")
      .def(py::init([](const HybridParams& p, const TaskTrajectory& t, std::shared_ptr<HybridState> st,
                       WrenchEstimate* est) { return new HybridController(p, t, std::move(st), est); }),
           py::kw_only(), py::arg("params"), py::arg("trajectory"), py::arg("state") = nullptr,
           py::arg("estimate") = nullptr, py::keep_alive<1, 5>())
      .def_property_readonly("params", &HybridController::params)
      .def_property_readonly("trajectory", &HybridController::trajectory)
      .def_property_readonly("state", &HybridController::state)
      .def(
          "reference",
          [](const HybridController& c, double t) {
            Vector3 p;
            Matrix3 R;
            c.reference(t, p, R);
            return py::make_tuple(np(p), np(R));
          },
          py::arg("t"), "(p_F (3,), R_F (3, 3)) reference pose at phase time t (after the phase began).");

  // ---- pure maths for tests and notebooks ---------------------------------------------------
  m.def(
      "make_robot_state",
      [](const py::object& q, const py::object& qd, const py::object& M, const py::object& bias,
         const py::object& J_WP, const py::object& Jdot_qd_WP, const py::object& p_WP, const py::object& R_WP,
         const py::object& F_ext_P_W, const py::object& q_min, const py::object& q_max, const py::object& tau_max,
         double time) {
        RobotState s;
        s.time = as_finite("time", time);
        s.q = as_vec<7>("q", q);
        s.qd = as_vec<7>("qd", qd);
        s.M = as_mat<7, 7>("M", M);
        s.bias = as_vec<7>("bias", bias);
        s.J_WP = as_mat<6, 7>("J_WP", J_WP);
        s.Jdot_qd_WP = as_vec<6>("Jdot_qd_WP", Jdot_qd_WP);
        s.p_WP = as_vec<3>("p_WP", p_WP);
        s.R_WP = as_mat<3, 3>("R_WP", R_WP);
        s.F_ext_P_W = as_vec<6>("F_ext_P_W", F_ext_P_W);
        s.q_min = as_vec<7>("q_min", q_min);
        s.q_max = as_vec<7>("q_max", q_max);
        s.tau_max = as_vec<7>("tau_max", tau_max);
        s.V_WP = s.J_WP * s.qd;
        s.p_WA = s.p_WP;
        s.R_WA = s.R_WP;
        s.F_ext_A.head<3>() = s.R_WP.transpose() * s.F_ext_P_W.head<3>();
        s.F_ext_A.tail<3>() = s.R_WP.transpose() * s.F_ext_P_W.tail<3>();
        return s;
      },
      py::kw_only(), py::arg("q"), py::arg("qd"), py::arg("M"), py::arg("bias"), py::arg("J_WP"),
      py::arg("Jdot_qd_WP"), py::arg("p_WP"), py::arg("R_WP"), py::arg("F_ext_P_W"), py::arg("q_min"),
      py::arg("q_max"), py::arg("tau_max"), py::arg("time") = 0.0,
      "A RobotState from arrays (no MuJoCo), for testing the laws; V_WP = J_WP qd, {a} = {p}.");

  m.def(
      "null_space_torque",
      [](const RobotState& s, const NullSpaceParams& p) {
        p.validate("null_space.");
        TaskSpaceTerms t;
        t.compute(s.M, s.J_WP, true, 0.0);
        return np(null_space_torque(p, s, t));
      },
      py::kw_only(), py::arg("state"), py::arg("params"), "tau_null (7,) of III-C for the state.");
  m.def(
      "task_torque",
      [](const RobotState& s, TaskDynamicsForm form, const py::object& accel, const py::object& wrench) {
        TaskSpaceTerms t;
        t.compute(s.M, s.J_WP, true, 0.0);
        return np(task_torque(form, t, s.M, s.J_WP, as_vec<6>("accel", accel) - s.Jdot_qd_WP,
                              as_vec<6>("wrench", wrench)));
      },
      py::kw_only(), py::arg("state"), py::arg("form"), py::arg("accel"), py::arg("wrench"),
      "Task part of tau (7,) (no C qd + N) for a task acceleration (6,) and wrench (6,) in {w}.");
  m.def("rotation_log", [](const py::object& R) { return np(rotation_log(as_mat<3, 3>("R", R))); }, py::arg("R"));
  m.def("rotation_exp", [](const py::object& v) { return np(rotation_exp(as_vec<3>("v", v))); }, py::arg("v"));
  m.def("euler_zyx_from_rotation", [](const py::object& R) { return np(euler_zyx_from_rotation(as_mat<3, 3>("R", R))); },
        py::arg("R"), "(gamma, beta, alpha) with R = Rz(alpha) Ry(beta) Rx(gamma).");
  m.def("euler_zyx_rate_matrix", [](const py::object& g) { return np(euler_zyx_rate_matrix(as_vec<3>("gba", g))); },
        py::arg("gba"), "S (3, 3): omega = S d/dt(gamma, beta, alpha).");
  m.def("euler_zyx_rate_matrix_dot",
        [](const py::object& g, const py::object& gd) {
          return np(euler_zyx_rate_matrix_dot(as_vec<3>("gba", g), as_vec<3>("gba_dot", gd)));
        },
        py::arg("gba"), py::arg("gba_dot"));
  m.def("time_scaling",
        [](double t, double duration, double blend) {
          const TimeScaling s = time_scaling(t, duration, blend);
          return py::make_tuple(s.s, s.s_dot, s.s_ddot);
        },
        py::arg("t"), py::arg("duration"), py::arg("blend"), "(s, s_dot, s_ddot) of trajectory.hpp.");
  m.def("screw_sigma", [](double p) { return np(screw_sigma(as_finite("pitch", p))); }, py::arg("pitch"));
  m.def("screw_T", [](const py::object& abg) { return np(screw_T(as_vec<3>("alpha_beta_gamma", abg))); },
        py::arg("alpha_beta_gamma"));
  m.def("screw_zeta",
        [](const py::object& p, const py::object& R) {
          return np(screw_zeta(as_vec<3>("p_HoPo_H", p), as_mat<3, 3>("R_HP", R)));
        },
        py::arg("p_HoPo_H"), py::arg("R_HP"), "zeta (5,) = [x, y, alpha, beta, gamma] of eq. (4).");
  m.def("screw_coupled_jacobian",
        [](const py::object& J, const py::object& abg, double p) {
          return np(screw_coupled_jacobian(as_mat<6, 7>("J_H", J), as_vec<3>("alpha_beta_gamma", abg),
                                           as_finite("pitch", p)));
        },
        py::arg("J_H"), py::arg("alpha_beta_gamma"), py::arg("pitch"), "J_zeta (5, 7) = T^-1 Sigma^+ J_H.");

  // ---- benchmark: one control tick vs one bare mj_step, same process -------------------------
  m.def(
      "bench_control_tick",
      [](const py::object& model, const py::object& data, Controller& controller, long n) {
        if (n < 1) throw py::value_error("n must be >= 1, got " + std::to_string(n));
        const mjModel* mm = model_ptr(model);
        mjData* dd = data_ptr(data);
        MujocoAdapter adapter(mm);
        RobotState s;
        Vector7 tau;
        double read_ns, law_ns, tick_ns, step_ns;
        {
          py::gil_scoped_release release;
          mj_forward(mm, dd);
          adapter.read(mm, dd, s);
          controller.reset(s);
          const double dt = 1e-3;
          read_ns = time_ns(n, [&] { adapter.read(mm, dd, s); });
          law_ns = time_ns(n, [&] { controller.compute(s, dt, tau); });
          tick_ns = time_ns(n, [&] {
            adapter.read(mm, dd, s);
            controller.compute(s, dt, tau);
          });
          // a bare mj_step from the same state each time (qpos, qvel, time restored)
          std::vector<mjtNum> qpos(dd->qpos, dd->qpos + mm->nq), qvel(dd->qvel, dd->qvel + mm->nv);
          const mjtNum t0 = dd->time;
          step_ns = time_ns(n, [&] {
            mju_copy(dd->qpos, qpos.data(), static_cast<int>(mm->nq));
            mju_copy(dd->qvel, qvel.data(), static_cast<int>(mm->nv));
            dd->time = t0;
            mj_step(mm, dd);
          });
          mju_copy(dd->qpos, qpos.data(), static_cast<int>(mm->nq));
          mju_copy(dd->qvel, qvel.data(), static_cast<int>(mm->nv));
          dd->time = t0;
          mj_forward(mm, dd);
        }
        py::dict out;
        out["adapter_read_ns"] = read_ns;
        out["law_ns"] = law_ns;
        out["tick_ns"] = tick_ns;
        out["mj_step_ns"] = step_ns;
        return out;
      },
      py::kw_only(), py::arg("model"), py::arg("data"), py::arg("controller"), py::arg("n") = 100000,
      "Mean ns of: adapter read, controller.compute, both (one tick), and one bare mj_step.");
}

}  // namespace screwsim::bind
