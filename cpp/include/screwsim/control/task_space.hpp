// Task-space dynamics of the arm at the control point {p} (paper II-A), in a world-fixed task
// frame {f}, and the orientation coordinates the laws servo.
//
// Joint-space dynamics (paper II-A, with our sign of the external wrench):
//   M(q) qdd + C(q, qd) qd + N(q) = tau + J_WP^T F_ext_P_W          F_ext = rho_a moved to {p}
// The task acceleration is xdd = J qdd + Jdot qd. A commanded task acceleration a (in {w}) and a
// commanded task wrench W (in {w}, about {p}) become joint torques by one of two forms:
//
//   kOperationalSpace (default):  tau = J^T (Lambda (a - Jdot qd) + W) + C qd + N,
//                                  Lambda = (J M^-1 J^T)^-1
//   kPseudoinverse (paper (1)):    tau = M J^+ (a - Jdot qd) + J^T W + C qd + N,
//                                  J^+ = J^T (J J^T)^-1
//
// Both give J M^-1 tau_task = a - Jdot qd, so in the task space xdd = a + Lambda^-1 (W + F_ext):
// with W = -F_ext (the paper's "- J_a^T rho_a" term) the task axes follow a exactly. They differ
// in the joint motion they choose (minimum kinetic energy vs. minimum norm of qdd).
//
// Null space (paper III-C): tau_null = P^T-projected joint torque that leaves xdd unchanged:
//   kDynamicallyConsistent:  tau_null = (I - J^T Jbar^T) tau_0,  Jbar = M^-1 J^T Lambda
//                            => J M^-1 tau_null = 0 exactly
//   kPseudoinverse (paper):  tau_null = (I - J^+ J) tau_0
//                            => J M^-1 tau_null != 0 in general (the "leak", see CONTROL.md)
//
// Everything is fixed-size: nothing here allocates.
#pragma once

#include <Eigen/Cholesky>

#include "screwsim/notation.hpp"
#include "screwsim/sim/robot_state.hpp"

namespace screwsim {

// A world-fixed task frame {f}: {w}, {s}, {h}, {c} or {d} (notation.hpp), given by the skill as
// a constant pose in {w} (the screw is assumed still, paper II-A.2).
struct TaskFrame {
  Matrix3 R_WF = Matrix3::Identity();  // orientation of {f} in {w}
  Vector3 p_WoFo_W = Vector3::Zero();  // origin of {f} in {w}, m
  // Throws std::invalid_argument("<name>.R_WF must be a rotation matrix ...") etc.
  void validate(const char* name) const;
};

// How the three orientation coordinates of the task state are formed.
enum class OrientationCoordinates {
  // Singularity-free (default): error e_R = log(R_ref R^T) expressed in {f}; rates are the
  // angular velocity in {f}; axes 3, 4, 5 are rotations about {f}'s x, y, z.
  kRotationVector,
  // The paper's state: z-y-x Euler angles (alpha, beta, gamma) of {p} in {f},
  // R_FP = Rz(alpha) Ry(beta) Rx(gamma); axes 3, 4, 5 hold (gamma, beta, alpha), i.e. the
  // angle about x, y, z. Singular at beta = +-pi/2.
  kEulerZYX,
};

enum class TaskDynamicsForm { kOperationalSpace, kPseudoinverse };
enum class NullSpaceProjector { kDynamicallyConsistent, kPseudoinverse };

// ---- orientation helpers ----------------------------------------------------------------

// Angle wrapped to (-pi, pi].
double wrap_angle(double a);
// Rotation vector v with exp([v]x) = R (angle in [0, pi]).
Vector3 rotation_log(const Matrix3& R);
// exp([v]x).
Matrix3 rotation_exp(const Vector3& v);
// z-y-x Euler angles of R = Rz(alpha) Ry(beta) Rx(gamma), returned in axis order
// (gamma, beta, alpha) (about x, y, z).
Vector3 euler_zyx_from_rotation(const Matrix3& R);
Matrix3 rotation_from_euler_zyx(const Vector3& gamma_beta_alpha);
// S with omega = S * d/dt(gamma, beta, alpha), omega expressed in the fixed frame {f}.
Matrix3 euler_zyx_rate_matrix(const Vector3& gamma_beta_alpha);
// dS/dt for the rates gba_dot.
Matrix3 euler_zyx_rate_matrix_dot(const Vector3& gamma_beta_alpha, const Vector3& gba_dot);

// ---- task-space terms at one state -------------------------------------------------------

// Factorizations shared by the task-space and null-space torques of one tick.
// [in] M (7x7, SPD), J (6x7, [v; w] of {p} in {w}). regularization (>= 0) is added to the
// diagonal of J M^-1 J^T (resp. J J^T) before factorizing, against singular postures.
struct TaskSpaceTerms {
  Eigen::LLT<Matrix7> M_llt;
  Matrix76 Minv_Jt = Matrix76::Zero();     // M^-1 J^T
  Eigen::LLT<Matrix6> Lambda_inv_llt;     // of J M^-1 J^T (+ regularization)
  Eigen::LLT<Matrix6> JJt_llt;            // of J J^T (+ regularization), pseudoinverse forms only
  bool have_pinv = false;

  void compute(const Matrix7& M, const Matrix67& J, bool need_pinv, double regularization);
  // Lambda x (6-vector) without forming Lambda.
  Vector6 lambda_times(const Vector6& x) const { return Lambda_inv_llt.solve(x); }
  // J^+ x = J^T (J J^T)^-1 x (needs need_pinv).
  Vector7 pinv_times(const Matrix67& J, const Vector6& x) const { return J.transpose() * JJt_llt.solve(x); }
};

// Task part of the torque (without C qd + N) for a task acceleration a_W already reduced by
// Jdot qd (i.e. a_W - Jdot_qd_WP) and a task wrench W_W, both in {w} about {p}.
Vector7 task_torque(TaskDynamicsForm form, const TaskSpaceTerms& t, const Matrix7& M, const Matrix67& J,
                    const Vector6& a_minus_Jdqd_W, const Vector6& W_W);

// Projects tau_0 (7) into the null space of J with the chosen projector.
Vector7 project_null_space(NullSpaceProjector projector, const TaskSpaceTerms& t, const Matrix67& J,
                           const Vector7& tau_0);

}  // namespace screwsim
