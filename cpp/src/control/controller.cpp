#include "screwsim/control/controller.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

namespace screwsim {

namespace {

template <typename V>
void check_gains(const char* name, const V& g) {
  for (int i = 0; i < g.size(); ++i) {
    if (!std::isfinite(g[i]) || g[i] < 0.0)
      throw std::invalid_argument(std::string(name) + " must be finite and >= 0, got " +
                                  std::to_string(g[i]) + " at index " + std::to_string(i));
  }
}

void check_gain(const char* name, double g) {
  if (!std::isfinite(g) || g < 0.0)
    throw std::invalid_argument(std::string(name) + " must be finite and >= 0, got " + std::to_string(g));
}

}  // namespace

Vector3 rotation_error(const Matrix3& R_target, const Matrix3& R) {
  const Eigen::AngleAxisd aa(R_target * R.transpose());
  return aa.angle() * aa.axis();
}

JointPDController::JointPDController(const Vector7& q_ref, const Vector7& kp, const Vector7& kd)
    : q_ref_(q_ref), kp_(kp), kd_(kd) {
  if (!q_ref.allFinite()) throw std::invalid_argument("q_ref must be finite");
  check_gains("kp", kp);
  check_gains("kd", kd);
}

void JointPDController::compute(const RobotState& s, double, Eigen::Ref<Vector7> tau) {
  tau = kp_.cwiseProduct(q_ref_ - s.q) - kd_.cwiseProduct(s.qd) + s.bias;
}

PoseHoldController::PoseHoldController(const Vector3& p_ref_W, const Matrix3& R_ref_W, double kp_lin,
                                       double kd_lin, double kp_rot, double kd_rot, double d_null)
    : p_ref_(p_ref_W), R_ref_(R_ref_W), kp_lin_(kp_lin), kd_lin_(kd_lin), kp_rot_(kp_rot),
      kd_rot_(kd_rot), d_null_(d_null) {
  if (!p_ref_W.allFinite()) throw std::invalid_argument("p_ref must be finite");
  if (!R_ref_W.allFinite() || (R_ref_W.transpose() * R_ref_W - Matrix3::Identity()).norm() > 1e-6 ||
      R_ref_W.determinant() < 0.0)
    throw std::invalid_argument("R_ref must be a rotation matrix");
  check_gain("kp_lin", kp_lin);
  check_gain("kd_lin", kd_lin);
  check_gain("kp_rot", kp_rot);
  check_gain("kd_rot", kd_rot);
  check_gain("d_null", d_null);
}

void PoseHoldController::compute(const RobotState& s, double, Eigen::Ref<Vector7> tau) {
  error_.head<3>() = p_ref_ - s.p_WP;
  error_.tail<3>() = rotation_error(R_ref_, s.R_WP);
  Vector6 F;
  F.head<3>() = kp_lin_ * error_.head<3>() - kd_lin_ * s.V_WP.head<3>();
  F.tail<3>() = kp_rot_ * error_.tail<3>() - kd_rot_ * s.V_WP.tail<3>();
  // null-space damping with the dynamically consistent projector N = I - J^T Jbar^T,
  // Jbar = M^-1 J^T (J M^-1 J^T)^-1
  const Matrix76 MinvJt = s.M.ldlt().solve(s.J_WP.transpose());
  const Matrix6 Lambda = (s.J_WP * MinvJt).inverse();
  const Matrix76 Jbar = MinvJt * Lambda;
  const Matrix7 N = Matrix7::Identity() - s.J_WP.transpose() * Jbar.transpose();
  tau = s.J_WP.transpose() * F + N * (-d_null_ * s.qd) + s.bias;
}

int PoseHoldController::aux(double* out) const {
  for (int i = 0; i < 6; ++i) out[i] = error_[i];
  return 6;
}

}  // namespace screwsim
