// Admittance producing desired trajectories from a wrench, paper III-B:
//
//   M_o (pdd_d - pdd) + K_d (pd_d - pd) + K_s (p_d - p) = -f        (paper)
//
// written here for the compliant offset e = p_c - p_ref of the desired trajectory p_c from the
// phase's reference p_ref (p_c yields along the wrench f on the tool):
//
//   M_o edd + K_d ed + K_s e = f,          p_c = p_ref + e
//
// integrated once per tick with the trapezoidal rule (Tustin: A-stable, second order), and
// p_c, pd_c = pd_ref + ed, pdd_c = pdd_ref + edd are then tracked by the PID servo of eq. (1).
// f is the measured wrench (filtered F/T) or a modelled one (e.g. the thread model's, via
// WrenchEstimate, hybrid.hpp), expressed in the task frame.
//
// Units per axis: M_o kg (kg m^2), K_d N s/m (N m s/rad), K_s N/m (N m/rad).
// Paper: M_o = 10, K_d = 4000, K_s = 100: damping ratio K_d / (2 sqrt(M_o K_s)) = 63 (a
// strongly overdamped pair of poles, -0.025 and -400 1/s: a damper yielding 0.25 mm/s per N).
// The rule is pure maths (no robot), as ros2_controllers' AdmittanceRule.
#pragma once

#include <string>

#include "screwsim/notation.hpp"

namespace screwsim {

struct AdmittanceParams {
  Vector6 M_o = Vector6::Constant(10.0);    // kg, kg m^2
  Vector6 K_d = Vector6::Constant(4000.0);  // N s/m, N m s/rad
  Vector6 K_s = Vector6::Constant(100.0);   // N/m, N m/rad

  void validate(const std::string& prefix) const;  // M_o > 0, K_d >= 0, K_s >= 0, finite
  double damping_ratio(int i) const;               // K_d / (2 sqrt(M_o K_s)); inf if K_s = 0
};

struct AdmittanceState {
  Vector6 e = Vector6::Zero();      // offset of the desired trajectory, m (rad)
  Vector6 e_dot = Vector6::Zero();  // m/s (rad/s)
  Vector6 e_ddot = Vector6::Zero(); // m/s^2 (rad/s^2)
};

// Advance axis i by dt under the wrench component f (held over the step).
void admittance_update_axis(const AdmittanceParams& p, int i, double f, double dt, AdmittanceState& s);

}  // namespace screwsim
