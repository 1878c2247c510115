// What a controller may know at one control tick: the arm's joint state and dynamics,
// the kinematics of the control point {p}, and the F/T sensor's reading.
//
// Filled by MujocoAdapter::read() from mjData; the control laws see only this struct (Eigen
// types), so they can be tested without MuJoCo. Nothing here is ground truth about the screw:
// the screw's pose is kept apart in SceneTruth, for logging and scoring only.
#pragma once

#include "screwsim/notation.hpp"

namespace screwsim {

struct RobotState {
  double time = 0.0;  // s

  // joint space
  Vector7 q = Vector7::Zero();     // rad
  Vector7 qd = Vector7::Zero();    // rad/s
  Matrix7 M = Matrix7::Zero();     // joint-space inertia incl. armature and tool, kg m^2
  Vector7 bias = Vector7::Zero();  // C(q, qd) qd + N(q): Coriolis, centrifugal, gravity, N m
  Vector7 q_min = Vector7::Zero(); // joint limits, rad
  Vector7 q_max = Vector7::Zero();
  Vector7 tau_max = Vector7::Zero();  // actuator torque limits, N m

  // control point {p}: a point fixed in the tool with the orientation of the tip frame {t}
  Vector3 p_WP = Vector3::Zero();        // position in {w}, m
  Matrix3 R_WP = Matrix3::Identity();    // orientation in {w}
  Matrix67 J_WP = Matrix67::Zero();      // [v; w] of {p} in {w} = J_WP qd
  Vector6 Jdot_qd_WP = Vector6::Zero();  // dJ/dt qd, the velocity-product acceleration of {p}
  Vector6 V_WP = Vector6::Zero();        // twist of {p} in {w}: J_WP qd

  // F/T sensor {a}
  Vector3 p_WA = Vector3::Zero();
  Matrix3 R_WA = Matrix3::Identity();
  Vector6 F_raw_A = Vector6::Zero();  // raw sensor reading in {a} (MuJoCo force/torque sensors)
  // rho_a: gravity-compensated wrench exerted on the tool by its surroundings, in {a},
  // torque about {a}'s origin (paper II-A)
  Vector6 F_ext_A = Vector6::Zero();
  // the same wrench expressed in {w} with the torque about the control point {p}
  Vector6 F_ext_P_W = Vector6::Zero();
};

// Ground truth for logging and scoring only; never passed to a controller or monitor.
struct SceneTruth {
  Vector3 p_WS = Vector3::Zero();                    // screw frame origin, m
  Eigen::Vector4d quat_WS{1.0, 0.0, 0.0, 0.0};       // screw orientation (w x y z)
  // what RobotState would hold with perfect sensors (sensor_model.hpp): rho_a in the true {a}
  // and the true control point; equal to the RobotState's values when the sensor model is off
  Vector6 F_ext_A = Vector6::Zero();
  Vector3 p_WP = Vector3::Zero();
  // the environment's contact force on the tool (normal + friction) in {w}, N, from the
  // simulator's contacts (zero without the friction plugin)
  Vector3 F_contact_W = Vector3::Zero();
};

}  // namespace screwsim
