// Force servo on a task axis, paper II-B.1: the axis' component of the wrench term in (3) is
// replaced by the servo
//
//   f_cmd = f_d + kp f_e + ki * integral(f_e dt),     f_e = f_d - f_meas
//
// and the axis' acceleration by  a_i = xdd_ref_i + kv (xd_ref_i - xd_i)  (the paper's
// [s xdd]_3 = 0, plus optional damping kv of motion along the axis).
//
// Sign: f_d is the force (torque) the TOOL APPLIES to its surroundings along the task axis;
// f_meas = -rho_i (rho: the wrench on the tool, F/T reading). In {c}, {d} or {h}, whose z axis
// points out of the tip into the part, pressing with 1 N is f_d = +1 on axis 2.
//
// With the surface still, the applied force obeys f = f_cmd + d (d: any unmodelled force), so
// the error decays as  f_e(t) = f_e(0) exp(-t / T_f),  T_f = (1 + kp) / ki.
// Units: ki 1/s, kp dimensionless, kv 1/s. Paper: ki = 0.5 (T_f = 2 s), kp = 0. The paper has no
// kv ([s xdd]_3 = 0); we default to kv = 20 1/s so that a force axis that loses contact (slides
// off an edge) moves at a bounded speed f_d / (Lambda kv) instead of accelerating.
#pragma once

#include <limits>
#include <string>

#include "screwsim/notation.hpp"

namespace screwsim {

struct ForceServoGains {
  Vector6 ki = Vector6::Constant(0.5);  // 1/s
  Vector6 kp = Vector6::Zero();         // -
  Vector6 kv = Vector6::Constant(20.0); // 1/s, damping of the motion along force axes (not in the paper)
  Vector6 integral_limit = Vector6::Constant(std::numeric_limits<double>::infinity());  // N s

  void validate(const std::string& prefix) const;  // finite, >= 0; integral_limit > 0 (may be inf)
};

struct ForceServoState {
  Vector6 integral = Vector6::Zero();  // integral of f_e dt, N s (N m s)
};

// One axis: advances the integral and returns f_cmd.
inline double force_servo_axis(const ForceServoGains& g, int i, double f_d, double f_meas, double dt,
                               ForceServoState& s) {
  const double fe = f_d - f_meas;
  double I = s.integral[i] + fe * dt;
  const double lim = g.integral_limit[i];
  I = I > lim ? lim : (I < -lim ? -lim : I);
  s.integral[i] = I;
  return f_d + g.kp[i] * fe + g.ki[i] * I;
}

}  // namespace screwsim
