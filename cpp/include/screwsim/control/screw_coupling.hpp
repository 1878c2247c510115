// Screw-coupled task state, paper III-B, eq. (4). While the screw turns in its thread, its
// axial advance is tied to its rotation: dz = p dtheta / 2 pi along the hole axis. The task
// state in the hole frame {h} drops z:
//
//   zeta = [x, y, alpha, beta, gamma]      (alpha, beta, gamma: z-y-x Euler angles of {p} in {h})
//
//   h_v = Sigma T zeta_dot,   Sigma = [1 0 0 0 0; 0 1 0 0 0; 0 0 0 0 p/2pi;           (4)
//                                      0 0 1 0 0; 0 0 0 1 0; 0 0 0 0 1],
//                             T = diag(I_2, S),  omega = S (alpha_dot, beta_dot, gamma_dot)
//
// and with h_v = J_h qd:  zeta_dot = T^-1 Sigma^+ J_h qd = J_zeta qd.
// In the hybrid law (hybrid.hpp) the pitch coupling slaves the axial translation (axis 2 of
// {h}) to the measured rotation about the axis: z_ref += p/2pi theta, zd_ref += p/2pi omega_z,
// zdd_ref += p/2pi a_theta, whatever mode axis 2 is in (the paper holds it under force control).
// Order here is the paper's (alpha first); the hybrid law's axes 3, 4, 5 are (gamma, beta, alpha).
// A right-hand thread with {h}'s z into the hole advances +z for a positive rotation about z.
#pragma once

#include "screwsim/notation.hpp"

namespace screwsim {

using Vector5 = Eigen::Matrix<double, 5, 1>;
using Matrix65 = Eigen::Matrix<double, 6, 5>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;
using Matrix57 = Eigen::Matrix<double, 5, kArmDof>;

// Sigma of eq. (4) for the pitch p (m per turn).
Matrix65 screw_sigma(double pitch);
// T = diag(I_2, S(alpha, beta, gamma)).
Matrix5 screw_T(const Vector3& alpha_beta_gamma);
// zeta of the pose of {p} in {h}: position p_HoPo_H (m) and orientation R_HP.
Vector5 screw_zeta(const Vector3& p_HoPo_H, const Matrix3& R_HP);
// J_zeta = T^-1 Sigma^+ J_H, with J_H (6x7) the Jacobian of {p} expressed in {h} ([v; w]).
Matrix57 screw_coupled_jacobian(const Matrix67& J_H, const Vector3& alpha_beta_gamma, double pitch);

}  // namespace screwsim
