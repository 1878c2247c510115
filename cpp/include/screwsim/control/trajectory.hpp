// Reference motion of one phase in its task frame {f}: a straight line and/or a rotation about
// a fixed axis through the control point, at constant speed between smooth blends:
//
//   p_ref(t) = p_0 + s(t) dp,        R_ref(t) = exp([s(t) dr]x) R_0          (dp, dr in {f})
//   s(t): 0 -> 1 over `duration`; velocity ramps up and down over `blend` with a smoothstep
//         (3u^2 - 2u^3), constant in between; peak speed |dp| / (duration - blend).
//
// The pose (p_0, R_0) is the pose of {p} when the phase starts (start = kCurrent) or given in
// {f}, then moved by `offset` = [dp_0 (m); rotation vector (rad)] in {f}: e.g. an impedance
// equilibrium d below the surface is offset = (0, 0, d) in a frame whose z points into it.
// `force` holds f_d per axis for force-controlled axes (applied by the tool, force_servo.hpp),
// ramped with a smoothstep from the applied force at the phase start over `force_ramp`
// (0: a step).
#pragma once

#include <string>

#include "screwsim/notation.hpp"

namespace screwsim {

struct TimeScaling {
  double s = 0.0, s_dot = 0.0, s_ddot = 0.0;
};
// s(t) as above; duration 0 means s = 1 at once (a step to the offset pose and hold).
TimeScaling time_scaling(double t, double duration, double blend);
// 3u^2 - 2u^3 for u in [0, 1] (0 below, 1 above).
double smoothstep(double u);

struct TaskTrajectory {
  enum class Start { kCurrent, kGiven };
  Start start = Start::kCurrent;
  Vector3 p_0_F = Vector3::Zero();     // used with kGiven, m in {f}
  Matrix3 R_0_F = Matrix3::Identity(); // used with kGiven
  Vector6 offset = Vector6::Zero();    // [m; rad] in {f}
  Vector3 dp_F = Vector3::Zero();      // m, in {f}
  Vector3 dr_F = Vector3::Zero();      // rotation vector, rad, in {f}
  double duration = 0.0;               // s
  double blend = 0.0;                  // s, <= duration / 2
  Vector6 force = Vector6::Zero();     // N, N m: applied by the tool, in {f}
  double force_ramp = 0.0;             // s

  void validate(const std::string& prefix) const;
};

}  // namespace screwsim
