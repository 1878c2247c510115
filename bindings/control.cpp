// Bindings of the control laws (pure Eigen, no MuJoCo).
#include "common.hpp"
#include "screwsim/control/controller.hpp"

namespace screwsim::bind {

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
}

}  // namespace screwsim::bind
