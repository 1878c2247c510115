// Parameter validation and the small laws: admittance rule, null space, screw coupling,
// trajectories.
#include <cmath>
#include <limits>
#include <stdexcept>

#include "screwsim/control/admittance.hpp"
#include "screwsim/control/check.hpp"
#include "screwsim/control/force_servo.hpp"
#include "screwsim/control/impedance.hpp"
#include "screwsim/control/null_space.hpp"
#include "screwsim/control/pose_servo.hpp"
#include "screwsim/control/screw_coupling.hpp"
#include "screwsim/control/trajectory.hpp"

namespace screwsim {

namespace {

// > 0, inf allowed (no limit)
void check_limit(const std::string& name, const Vector6& v) {
  for (int i = 0; i < 6; ++i) {
    if (std::isnan(v[i]) || v[i] <= 0.0)
      throw std::invalid_argument(name + "[" + std::to_string(i) + "] must be > 0 (inf: no limit), got " +
                                  check::fmt(v[i]));
  }
}

}  // namespace

// ---- eq. (1) -------------------------------------------------------------------------------
void PoseServoGains::validate(const std::string& prefix) const {
  check::non_negative(prefix + "kp", kp);
  check::non_negative(prefix + "kv", kv);
  check::non_negative(prefix + "ki", ki);
  check_limit(prefix + "integral_limit", integral_limit);
  for (int i = 0; i < 6; ++i) {
    if (ki[i] > 0.0 && !(kv[i] * kp[i] > ki[i]))
      throw std::invalid_argument(prefix + "ki[" + std::to_string(i) + "] = " + check::fmt(ki[i]) +
                                  " makes the PID unstable: needs kv*kp > ki, kv*kp = " +
                                  check::fmt(kv[i] * kp[i]));
  }
}

// ---- eq. (2) -------------------------------------------------------------------------------
void ImpedanceParams::validate(const std::string& prefix) const {
  check::positive(prefix + "m_o", m_o);
  check::non_negative(prefix + "k_d", k_d);
  check::non_negative(prefix + "k_s", k_s);
}

// ---- II-B.1 --------------------------------------------------------------------------------
void ForceServoGains::validate(const std::string& prefix) const {
  check::non_negative(prefix + "ki", ki);
  check::non_negative(prefix + "kp", kp);
  check::non_negative(prefix + "kv", kv);
  check_limit(prefix + "integral_limit", integral_limit);
}

// ---- III-B ---------------------------------------------------------------------------------
void AdmittanceParams::validate(const std::string& prefix) const {
  check::positive(prefix + "M_o", M_o);
  check::non_negative(prefix + "K_d", K_d);
  check::non_negative(prefix + "K_s", K_s);
}

double AdmittanceParams::damping_ratio(int i) const {
  if (K_s[i] <= 0.0) return std::numeric_limits<double>::infinity();
  return K_d[i] / (2.0 * std::sqrt(M_o[i] * K_s[i]));
}

void admittance_update_axis(const AdmittanceParams& p, int i, double f, double dt, AdmittanceState& s) {
  // x = [e, v], x' = A x + B f, A = [0 1; -K/M -D/M], B = [0; 1/M]; trapezoidal rule:
  // (I - h A / 2) x_new = (I + h A / 2) x + h B f
  const double M = p.M_o[i], D = p.K_d[i], K = p.K_s[i], h = dt;
  const double e = s.e[i], v = s.e_dot[i];
  const double r0 = e + 0.5 * h * v;
  const double r1 = -0.5 * h * K / M * e + (1.0 - 0.5 * h * D / M) * v + h * f / M;
  const double a11 = 1.0 + 0.5 * h * D / M;
  const double det = a11 + 0.25 * h * h * K / M;
  const double e_new = (a11 * r0 + 0.5 * h * r1) / det;
  const double v_new = (-0.5 * h * K / M * r0 + r1) / det;
  s.e[i] = e_new;
  s.e_dot[i] = v_new;
  s.e_ddot[i] = (f - D * v_new - K * e_new) / M;
}

// ---- III-C ---------------------------------------------------------------------------------
void NullSpaceParams::validate(const std::string& prefix) const {
  check::non_negative(prefix + "k", k);
  check::non_negative(prefix + "d", d);
}

Vector7 joint_limit_potential_gradient(const Vector7& q, const Vector7& q_min, const Vector7& q_max, double k) {
  return 2.0 * k * (q - 0.5 * (q_min + q_max));
}

Vector7 null_space_torque(const NullSpaceParams& p, const RobotState& s, const TaskSpaceTerms& t) {
  if (p.projector == NullSpaceProjector::kPseudoinverse && !t.have_pinv)
    throw std::logic_error("null_space_torque: the paper projector needs TaskSpaceTerms with need_pinv");
  Vector7 tau_0 = -p.d * s.qd;
  if (p.posture) tau_0 -= joint_limit_potential_gradient(s.q, s.q_min, s.q_max, p.k);
  return project_null_space(p.projector, t, s.J_WP, tau_0);
}

// ---- eq. (4) -------------------------------------------------------------------------------
Matrix65 screw_sigma(double pitch) {
  Matrix65 S = Matrix65::Zero();
  S(0, 0) = 1.0;
  S(1, 1) = 1.0;
  S(2, 4) = pitch / (2.0 * M_PI);
  S(3, 2) = 1.0;
  S(4, 3) = 1.0;
  S(5, 4) = 1.0;
  return S;
}

Matrix5 screw_T(const Vector3& abg) {
  // euler_zyx_rate_matrix takes (gamma, beta, alpha) and its columns are the rates of
  // (gamma, beta, alpha); the paper orders (alpha, beta, gamma).
  const Matrix3 S_gba = euler_zyx_rate_matrix(Vector3(abg[2], abg[1], abg[0]));
  Matrix5 T = Matrix5::Zero();
  T(0, 0) = 1.0;
  T(1, 1) = 1.0;
  T.block<3, 1>(2, 2) = S_gba.col(2);
  T.block<3, 1>(2, 3) = S_gba.col(1);
  T.block<3, 1>(2, 4) = S_gba.col(0);
  return T;
}

Vector5 screw_zeta(const Vector3& p_HoPo_H, const Matrix3& R_HP) {
  const Vector3 gba = euler_zyx_from_rotation(R_HP);
  Vector5 z;
  z << p_HoPo_H.x(), p_HoPo_H.y(), gba[2], gba[1], gba[0];
  return z;
}

Matrix57 screw_coupled_jacobian(const Matrix67& J_H, const Vector3& abg, double pitch) {
  const Matrix65 Sigma = screw_sigma(pitch);
  const Matrix5 StS = Sigma.transpose() * Sigma;
  const Eigen::Matrix<double, 5, 6> Sigma_pinv = StS.inverse() * Sigma.transpose();
  return screw_T(abg).inverse() * (Sigma_pinv * J_H);
}

// ---- trajectories --------------------------------------------------------------------------
double smoothstep(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * (3.0 - 2.0 * u);
}

TimeScaling time_scaling(double t, double T, double tb) {
  TimeScaling r;
  // durations below 1e-300 s are a step: 1 / (T - tb) would overflow (found by fuzzing)
  if (!(T > 1e-300) || t >= T) {
    r.s = 1.0;
    return r;
  }
  if (t <= 0.0) return r;
  const double vpk = 1.0 / (T - tb);
  auto ramp = [&](double tau, double& s, double& sd, double& sdd) {  // tau in [0, tb]
    const double u = tau / tb;
    s = vpk * tb * (u * u * u - 0.5 * u * u * u * u);
    sd = vpk * u * u * (3.0 - 2.0 * u);
    sdd = vpk * 6.0 * u * (1.0 - u) / tb;
  };
  if (tb > 0.0 && t < tb) {
    ramp(t, r.s, r.s_dot, r.s_ddot);
  } else if (t <= T - tb) {
    r.s = vpk * (0.5 * tb + (t - tb));
    r.s_dot = vpk;
  } else {
    double s, sd, sdd;
    ramp(T - t, s, sd, sdd);
    r.s = 1.0 - s;
    r.s_dot = sd;
    r.s_ddot = -sdd;
  }
  return r;
}

void TaskTrajectory::validate(const std::string& prefix) const {
  if (start == Start::kGiven) {
    check::finite(prefix + "p_0_F", p_0_F);
    check::rotation(prefix + "R_0_F", R_0_F);
  }
  check::finite(prefix + "offset", offset);
  check::finite(prefix + "dp_F", dp_F);
  check::finite(prefix + "dr_F", dr_F);
  check::non_negative(prefix + "duration", duration);
  check::non_negative(prefix + "blend", blend);
  if (blend > 0.5 * duration)
    throw std::invalid_argument(prefix + "blend must be <= duration / 2 = " + check::fmt(0.5 * duration) +
                                ", got " + check::fmt(blend));
  check::finite(prefix + "force", force);
  check::non_negative(prefix + "force_ramp", force_ramp);
}

}  // namespace screwsim
