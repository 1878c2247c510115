// PID pose servo, paper eq. (1), on each task axis i under position control:
//
//   a_i = xdd_ref_i + kv_i (xd_ref_i - xd_i) + kp_i e_i + ki_i * integral(e_i dt),
//   e = x_ref - x
//
// The task acceleration a goes through the task dynamics (task_space.hpp), which with an
// exact model makes the error obey  e''' + kv e'' + kp e' + ki e = 0  (stable iff kv kp > ki).
// Gains are acceleration gains: kp [1/s^2], kv [1/s], ki [1/s^3]; the paper uses kp = 400,
// kv = 35, ki = 500 on every axis (closed-loop poles -1.42 and -16.8 +- 8.4j).
// integral_limit bounds |integral(e dt)| per axis (m s or rad s); inf = no bound (paper).
#pragma once

#include <limits>
#include <string>

#include "screwsim/notation.hpp"

namespace screwsim {

struct PoseServoGains {
  Vector6 kp = Vector6::Constant(400.0);  // 1/s^2
  Vector6 kv = Vector6::Constant(35.0);   // 1/s
  Vector6 ki = Vector6::Constant(500.0);  // 1/s^3
  Vector6 integral_limit = Vector6::Constant(std::numeric_limits<double>::infinity());  // m s, rad s

  // Finite, >= 0, integral_limit > 0 (may be inf), and kv kp > ki where ki > 0 (Hurwitz).
  void validate(const std::string& prefix) const;
};

// Per-trial state of the servo: the integral of the error, per axis, in the task frame.
struct PoseServoState {
  Vector6 integral = Vector6::Zero();
};

// One axis of eq. (1); advances the integral by e dt (clamped) and returns the acceleration.
inline double pose_servo_axis(const PoseServoGains& g, int i, double e, double e_dot, double xdd_ref,
                              double dt, PoseServoState& s) {
  double I = s.integral[i] + e * dt;
  const double lim = g.integral_limit[i];
  I = I > lim ? lim : (I < -lim ? -lim : I);
  s.integral[i] = I;
  return xdd_ref + g.kv[i] * e_dot + g.kp[i] * e + g.ki[i] * I;
}

}  // namespace screwsim
