#include "screwsim/control/hybrid.hpp"

#include <cmath>
#include <stdexcept>

#include "screwsim/control/check.hpp"

namespace screwsim {

const char* axis_mode_name(AxisMode m) {
  switch (m) {
    case AxisMode::kPosition: return "position";
    case AxisMode::kImpedance: return "impedance";
    case AxisMode::kForce: return "force";
    case AxisMode::kAdmittance: return "admittance";
  }
  return "?";
}

ConstantWrenchEstimate::ConstantWrenchEstimate(const Vector6& F_P_W) { set(F_P_W); }

void ConstantWrenchEstimate::set(const Vector6& F_P_W) {
  check::finite("wrench", F_P_W);
  F_ = F_P_W;
}

void HybridParams::validate() const {
  frame.validate("frame");
  for (int i = 0; i < 6; ++i) {
    const int m = static_cast<int>(modes[i]);
    if (m < 0 || m > 3)
      throw std::invalid_argument("modes[" + std::to_string(i) + "] must be a mode 0..3, got " + std::to_string(m));
  }
  position.validate("position.");
  impedance.validate("impedance.");
  force.validate("force.");
  admittance.validate("admittance.");
  null_space.validate("null_space.");
  check::non_negative("force_filter_hz", force_filter_hz);
  check::finite("screw_pitch", screw_pitch);
  check::non_negative("blend_time", blend_time);
  check::non_negative("regularization", regularization);
}

HybridParams HybridParams::virtual_wall(const TaskFrame& contact_frame) {
  HybridParams p;
  p.frame = contact_frame;
  p.modes = {AxisMode::kImpedance, AxisMode::kImpedance, AxisMode::kImpedance,
             AxisMode::kPosition,  AxisMode::kPosition,  AxisMode::kPosition};
  return p;
}

HybridController::HybridController(const HybridParams& params, const TaskTrajectory& trajectory,
                                   std::shared_ptr<HybridState> state, WrenchEstimate* estimate)
    : params_(params),
      trajectory_(trajectory),
      state_(state ? std::move(state) : std::make_shared<HybridState>()),
      estimate_(estimate) {
  params_.validate();
  trajectory_.validate("trajectory.");
  if (params_.admittance_uses_estimate && estimate_ == nullptr)
    throw std::invalid_argument("estimate is required when admittance_uses_estimate is true");
}

void HybridController::reset(const RobotState& s) {
  HybridState& st = *state_;
  const HybridParams& P = params_;
  TaskFrame f = P.frame;
  if (P.frame_at_control_point) {
    f.R_WF = s.R_WP;
    f.p_WoFo_W = s.p_WP;
  }
  // Integrals carry over on axes whose frame, orientation coordinates and mode are unchanged.
  const bool same_frame = !P.reset_integrals && st.has_integrators &&
                          st.integrator_orientation == P.orientation &&
                          (st.integrator_frame.R_WF - f.R_WF).cwiseAbs().maxCoeff() < 1e-12 &&
                          (st.integrator_frame.p_WoFo_W - f.p_WoFo_W).cwiseAbs().maxCoeff() < 1e-12;
  for (int i = 0; i < 6; ++i) {
    const AxisMode m = P.modes[i];
    const bool same = same_frame && st.integrator_modes[i] == m;
    if (!(same && (m == AxisMode::kPosition || m == AxisMode::kAdmittance))) st.pid.integral[i] = 0.0;
    if (!(same && m == AxisMode::kForce)) st.force.integral[i] = 0.0;
    if (!(same && m == AxisMode::kAdmittance)) {
      st.admittance.e[i] = 0.0;
      st.admittance.e_dot[i] = 0.0;
      st.admittance.e_ddot[i] = 0.0;
    }
  }
  st.has_integrators = true;
  st.integrator_frame = f;
  st.integrator_modes = P.modes;
  st.integrator_orientation = P.orientation;

  st.frame = f;
  st.ticks = 0;
  st.blending = false;
  st.saturated_ticks = 0;
  const Matrix3 R_FW = f.R_WF.transpose();
  if (trajectory_.start == TaskTrajectory::Start::kCurrent) {
    st.p_0_F = R_FW * (s.p_WP - f.p_WoFo_W);
    st.R_0_F = R_FW * s.R_WP;
  } else {
    st.p_0_F = trajectory_.p_0_F;
    st.R_0_F = trajectory_.R_0_F;
  }
  st.p_0_F += trajectory_.offset.head<3>();
  st.R_0_F = rotation_exp(trajectory_.offset.tail<3>()) * st.R_0_F;
}

void HybridController::reference(double t, Vector3& p_F, Matrix3& R_F) const {
  const TimeScaling ts = time_scaling(t, trajectory_.duration, trajectory_.blend);
  p_F = state_->p_0_F + ts.s * trajectory_.dp_F;
  R_F = rotation_exp(ts.s * trajectory_.dr_F) * state_->R_0_F;
}

void HybridController::compute(const RobotState& s, double dt, Eigen::Ref<Vector7> tau) {
  HybridState& st = *state_;
  const HybridParams& P = params_;
  const TaskTrajectory& tr = trajectory_;
  const bool euler = P.orientation == OrientationCoordinates::kEulerZYX;

  const Vector6& rho_W = filter_wrench(P.force_filter_hz, dt, s.F_ext_P_W, st.filter);
  const double t = static_cast<double>(st.ticks) * dt;

  // measured state of {p} in {f}
  const Matrix3& R_WF = st.frame.R_WF;
  const Matrix3 R_FW = R_WF.transpose();
  const Vector3 p_F = R_FW * (s.p_WP - st.frame.p_WoFo_W);
  const Matrix3 R_FP = R_FW * s.R_WP;
  const Vector3 v_F = R_FW * s.V_WP.head<3>();
  const Vector3 w_F = R_FW * s.V_WP.tail<3>();
  const Vector3 f_F = R_FW * rho_W.head<3>();
  const Vector3 m_F = R_FW * rho_W.tail<3>();

  // reference at t
  const TimeScaling ts = time_scaling(t, tr.duration, tr.blend);
  const Vector3 p_r = st.p_0_F + ts.s * tr.dp_F;
  const Matrix3 R_r = rotation_exp(ts.s * tr.dr_F) * st.R_0_F;
  const Vector3 w_r = ts.s_dot * tr.dr_F;
  const Vector3 wd_r = ts.s_ddot * tr.dr_F;

  // errors, reference rates and feed-forward accelerations, wrench, in task coordinates
  Vector6 E, Ed, Xd_ref, A_ff, W;
  E.head<3>() = p_r - p_F;
  Xd_ref.head<3>() = ts.s_dot * tr.dp_F;
  Ed.head<3>() = Xd_ref.head<3>() - v_F;
  A_ff.head<3>() = ts.s_ddot * tr.dp_F;
  W.head<3>() = f_F;
  Matrix3 S = Matrix3::Identity(), S_dot = Matrix3::Zero();
  Vector3 phi_dot = w_F;
  if (!euler) {
    E.tail<3>() = rotation_log(R_r * R_FP.transpose());
    Xd_ref.tail<3>() = w_r;
    Ed.tail<3>() = w_r - w_F;
    A_ff.tail<3>() = wd_r;
    W.tail<3>() = m_F;
  } else {
    const Vector3 phi = euler_zyx_from_rotation(R_FP);
    const Vector3 phi_r = euler_zyx_from_rotation(R_r);
    S = euler_zyx_rate_matrix(phi);
    const Matrix3 S_r = euler_zyx_rate_matrix(phi_r);
    const Matrix3 S_r_inv = S_r.inverse();
    phi_dot = S.inverse() * w_F;
    const Vector3 phi_dot_r = S_r_inv * w_r;
    const Vector3 phi_ddot_r = S_r_inv * (wd_r - euler_zyx_rate_matrix_dot(phi_r, phi_dot_r) * phi_dot_r);
    for (int k = 0; k < 3; ++k) E[3 + k] = wrap_angle(phi_r[k] - phi[k]);
    Xd_ref.tail<3>() = phi_dot_r;
    Ed.tail<3>() = phi_dot_r - phi_dot;
    A_ff.tail<3>() = phi_ddot_r;
    W.tail<3>() = S.transpose() * m_F;  // generalized force conjugate to the Euler rates
    S_dot = euler_zyx_rate_matrix_dot(phi, phi_dot);
  }

  // the wrench the admittance axes yield to
  Vector6 W_adm = W;
  if (P.admittance_uses_estimate) {
    const Vector6 F = estimate_->wrench_P_W(s);
    W_adm.head<3>() = R_FW * F.head<3>();
    W_adm.tail<3>() = euler ? Vector3(S.transpose() * (R_FW * F.tail<3>())) : Vector3(R_FW * F.tail<3>());
  }

  if (st.ticks == 0) st.force_0 = -W;
  Vector6 f_d = tr.force;
  if (tr.force_ramp > 0.0) {
    const double u = smoothstep(t / tr.force_ramp);
    f_d = st.force_0 + u * (tr.force - st.force_0);
  }

  // eq. (4): axial translation slaved to the measured rotation about the axis
  const double k_pitch = P.screw_pitch / (2.0 * M_PI);
  if (k_pitch != 0.0) {
    const double theta_meas = ts.s * tr.dr_F.z() - E[5];  // rotation about z since the start
    const double theta_dot_meas = Xd_ref[5] - Ed[5];
    E[2] += k_pitch * theta_meas;
    Ed[2] += k_pitch * theta_dot_meas;
  }

  // per-axis laws: acceleration a and commanded wrench Wc in task coordinates; axis 2 last so
  // that the pitch coupling can feed axis 5's acceleration forward
  static constexpr int kOrder[6] = {0, 1, 3, 4, 5, 2};
  Vector6 a, Wc;
  for (int n = 0; n < 6; ++n) {
    const int i = kOrder[n];
    switch (P.modes[i]) {
      case AxisMode::kPosition:
        a[i] = pose_servo_axis(P.position, i, E[i], Ed[i], A_ff[i], dt, st.pid);
        Wc[i] = P.wrench_feedforward[i] ? -W[i] : 0.0;
        break;
      case AxisMode::kImpedance:
        a[i] = impedance_axis(P.impedance, i, E[i], Ed[i], A_ff[i], W[i]);
        Wc[i] = P.wrench_feedforward[i] ? -W[i] : 0.0;
        break;
      case AxisMode::kForce: {
        a[i] = A_ff[i] + P.force.kv[i] * Ed[i];
        Wc[i] = force_servo_axis(P.force, i, f_d[i], -W[i], dt, st.force);
        break;
      }
      case AxisMode::kAdmittance: {
        admittance_update_axis(P.admittance, i, W_adm[i], dt, st.admittance);
        const AdmittanceState& ad = st.admittance;
        a[i] = pose_servo_axis(P.position, i, E[i] + ad.e[i], Ed[i] + ad.e_dot[i], A_ff[i] + ad.e_ddot[i], dt,
                               st.pid);
        Wc[i] = P.wrench_feedforward[i] ? -W[i] : 0.0;
        break;
      }
    }
    if (i == 5 && k_pitch != 0.0) A_ff[2] += k_pitch * a[5];
  }

  const bool need_pinv = P.dynamics == TaskDynamicsForm::kPseudoinverse ||
                         P.null_space.projector == NullSpaceProjector::kPseudoinverse;
  terms_.compute(s.M, s.J_WP, need_pinv, P.regularization);

  // decoupled force axes: the motion axes' accelerations less what the force axes' net
  // wrench (commanded + measured external) gives them through Lambda^-1 = J M^-1 J^T
  const Matrix3 S_inv_T = euler ? Matrix3(S.transpose().inverse()) : Matrix3::Identity();
  if (P.decouple_force_axes) {
    Vector6 N = Vector6::Zero();
    bool any = false;
    for (int i = 0; i < 6; ++i)
      if (P.modes[i] == AxisMode::kForce) { N[i] = Wc[i] + W[i]; any = true; }
    if (any) {
      Vector6 N_W;
      N_W.head<3>() = R_WF * N.head<3>();
      N_W.tail<3>() = R_WF * (S_inv_T * N.tail<3>());
      const Vector6 dA_W = s.J_WP * (terms_.Minv_Jt * N_W);  // spatial acceleration in {w}
      Vector6 dA;
      dA.head<3>() = R_FW * dA_W.head<3>();
      dA.tail<3>() = R_FW * dA_W.tail<3>();
      if (euler) dA.tail<3>() = S.inverse() * dA.tail<3>();  // (S_dot phi_dot is in a already)
      for (int i = 0; i < 6; ++i)
        if (P.modes[i] != AxisMode::kForce) a[i] -= dA[i];
    }
  }

  // task coordinates -> spatial acceleration and wrench in {f} -> {w}
  Vector3 wd_cmd = a.tail<3>(), torque_c = Wc.tail<3>();
  if (euler) {
    wd_cmd = S * a.tail<3>() + S_dot * phi_dot;
    torque_c = S_inv_T * Wc.tail<3>();
  }
  Vector6 a_W, W_W;
  a_W.head<3>() = R_WF * a.head<3>();
  a_W.tail<3>() = R_WF * wd_cmd;
  a_W -= s.Jdot_qd_WP;
  W_W.head<3>() = R_WF * Wc.head<3>();
  W_W.tail<3>() = R_WF * torque_c;

  Vector7 out = task_torque(P.dynamics, terms_, s.M, s.J_WP, a_W, W_W) + s.bias +
                null_space_torque(P.null_space, s, terms_);

  // bumpless switch: a decaying offset from the previous phase's last torque
  if (st.ticks == 0 && st.has_tau_last && P.blend_time > 0.0) {
    st.blend_offset = st.tau_last - out;
    st.blending = true;
  }
  if (st.blending) {
    if (t >= P.blend_time) st.blending = false;
    else out += (1.0 - smoothstep(t / P.blend_time)) * st.blend_offset;
  }
  if (P.saturate) {
    bool sat = false;
    for (int j = 0; j < kArmDof; ++j) {
      const double lim = s.tau_max[j];
      if (out[j] > lim) { out[j] = lim; sat = true; }
      else if (out[j] < -lim) { out[j] = -lim; sat = true; }
    }
    if (sat) ++st.saturated_ticks;
  }
  tau = out;
  st.tau_last = out;
  st.has_tau_last = true;
  ++st.ticks;

  st.aux[0] = f_F.x(); st.aux[1] = f_F.y(); st.aux[2] = f_F.z();
  st.aux[3] = m_F.x(); st.aux[4] = m_F.y(); st.aux[5] = m_F.z();
  st.aux[6] = E.head<3>().norm();
  st.aux[7] = E.tail<3>().norm();
}

int HybridController::aux(double* out) const {
  for (int i = 0; i < kAuxSize; ++i) out[i] = state_->aux[i];
  return kAuxSize;
}

}  // namespace screwsim
