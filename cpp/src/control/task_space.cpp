#include "screwsim/control/task_space.hpp"

#include <cmath>

#include "screwsim/control/check.hpp"

namespace screwsim {

void TaskFrame::validate(const char* name) const {
  check::rotation(std::string(name) + ".R_WF", R_WF);
  check::finite(std::string(name) + ".p_WoFo_W", p_WoFo_W);
}

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

Vector3 rotation_log(const Matrix3& R) {
  Eigen::Quaterniond q(R);
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vector3 v = q.vec();
  const double n = v.norm();
  if (n < 1e-12) return 2.0 * v / q.w();
  return (2.0 * std::atan2(n, q.w()) / n) * v;
}

Matrix3 rotation_exp(const Vector3& v) {
  const double angle = v.norm();
  if (angle < 1e-12) {
    Matrix3 R = Matrix3::Identity();
    R(0, 1) = -v.z(); R(0, 2) = v.y();
    R(1, 0) = v.z();  R(1, 2) = -v.x();
    R(2, 0) = -v.y(); R(2, 1) = v.x();
    return R;
  }
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Vector3 euler_zyx_from_rotation(const Matrix3& R) {
  const double alpha = std::atan2(R(1, 0), R(0, 0));
  const double beta = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  const double gamma = std::atan2(R(2, 1), R(2, 2));
  return {gamma, beta, alpha};
}

Matrix3 rotation_from_euler_zyx(const Vector3& gba) {
  return (Eigen::AngleAxisd(gba[2], Vector3::UnitZ()) * Eigen::AngleAxisd(gba[1], Vector3::UnitY()) *
          Eigen::AngleAxisd(gba[0], Vector3::UnitX()))
      .toRotationMatrix();
}

Matrix3 euler_zyx_rate_matrix(const Vector3& gba) {
  const double cb = std::cos(gba[1]), sb = std::sin(gba[1]);
  const double ca = std::cos(gba[2]), sa = std::sin(gba[2]);
  Matrix3 S;
  // columns: d/dt gamma (about Rz Ry x), beta (about Rz y), alpha (about z)
  S << ca * cb, -sa, 0.0,
       sa * cb,  ca, 0.0,
       -sb,     0.0, 1.0;
  return S;
}

Matrix3 euler_zyx_rate_matrix_dot(const Vector3& gba, const Vector3& rates) {
  const double cb = std::cos(gba[1]), sb = std::sin(gba[1]);
  const double ca = std::cos(gba[2]), sa = std::sin(gba[2]);
  const double bd = rates[1], ad = rates[2];
  Matrix3 Sd;
  Sd << -sa * cb * ad - ca * sb * bd, -ca * ad, 0.0,
         ca * cb * ad - sa * sb * bd, -sa * ad, 0.0,
        -cb * bd,                      0.0,      0.0;
  return Sd;
}

void TaskSpaceTerms::compute(const Matrix7& M, const Matrix67& J, bool need_pinv, double regularization) {
  M_llt.compute(M);
  Minv_Jt = M_llt.solve(J.transpose());
  Matrix6 L = J * Minv_Jt;
  L.diagonal().array() += regularization;
  Lambda_inv_llt.compute(L);
  have_pinv = need_pinv;
  if (need_pinv) {
    Matrix6 JJt = J * J.transpose();
    JJt.diagonal().array() += regularization;
    JJt_llt.compute(JJt);
  }
}

Vector7 task_torque(TaskDynamicsForm form, const TaskSpaceTerms& t, const Matrix7& M, const Matrix67& J,
                    const Vector6& a_minus_Jdqd_W, const Vector6& W_W) {
  if (form == TaskDynamicsForm::kOperationalSpace)
    return J.transpose() * (t.lambda_times(a_minus_Jdqd_W) + W_W);
  return M * t.pinv_times(J, a_minus_Jdqd_W) + J.transpose() * W_W;
}

Vector7 project_null_space(NullSpaceProjector projector, const TaskSpaceTerms& t, const Matrix67& J,
                           const Vector7& tau_0) {
  if (projector == NullSpaceProjector::kDynamicallyConsistent) {
    // (I - J^T Lambda J M^-1) tau_0;  J M^-1 tau_0 = (M^-1 J^T)^T tau_0 since M = M^T
    const Vector6 JMinv_tau = t.Minv_Jt.transpose() * tau_0;
    return tau_0 - J.transpose() * t.lambda_times(JMinv_tau);
  }
  // (I - J^+ J) tau_0 = tau_0 - J^T (J J^T)^-1 J tau_0
  return tau_0 - J.transpose() * t.JJt_llt.solve(J * tau_0);
}

}  // namespace screwsim
