// Impedance on chosen task axes with an equilibrium point, paper eq. (2)-(3):
//
//   m_o xdd_e + k_d xd_e + k_s x_e = -rho,     x_e = x_o - x          (2)
//
// x_o is the equilibrium (the phase's reference), rho the external wrench component on the tool
// along the axis (F/T reading, filtered). Solved for the commanded task acceleration, as in the
// paper's replacement of [s xdd]_3 in (3):
//
//   a_i = xdd_o_i + (k_d_i xd_e_i + k_s_i x_e_i + rho_i) / m_o_i
//
// Together with the wrench feed-forward W_i = -rho_i of the task dynamics (the paper's
// "- J_a^T rho_a"), the closed loop along axis i is exactly (2). Steady state in contact:
// the tool pushes with k_s x_e, so an equilibrium d below a surface gives a force k_s d.
// Units per axis: m_o kg (kg m^2), k_d N s/m (N m s/rad), k_s N/m (N m/rad).
// Paper: m_o = 10, k_d = 200, k_s = 50 (damping ratio k_d / (2 sqrt(m_o k_s)) = 4.47).
#pragma once

#include <string>

#include "screwsim/notation.hpp"

namespace screwsim {

struct ImpedanceParams {
  Vector6 m_o = Vector6::Constant(10.0);   // kg, kg m^2
  Vector6 k_d = Vector6::Constant(200.0);  // N s/m, N m s/rad
  Vector6 k_s = Vector6::Constant(50.0);   // N/m, N m/rad

  void validate(const std::string& prefix) const;  // m_o > 0, k_d >= 0, k_s >= 0, finite
};

inline double impedance_axis(const ImpedanceParams& p, int i, double e, double e_dot, double xdd_o, double rho) {
  return xdd_o + (p.k_d[i] * e_dot + p.k_s[i] * e + rho) / p.m_o[i];
}

}  // namespace screwsim
