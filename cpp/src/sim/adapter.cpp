#include "screwsim/sim/adapter.hpp"

#include "screwsim/sim/plugins.hpp"

#include <memory>
#include <stdexcept>
#include <string>

namespace screwsim {

namespace {

int require(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::invalid_argument(std::string("scene has no element named '") + name + "'");
  return id;
}

}  // namespace

SceneIndex SceneIndex::resolve(const mjModel* m) {
  SceneIndex idx;
  static const char* joints[kArmDof] = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};
  static const char* motors[kArmDof] = {"m1", "m2", "m3", "m4", "m5", "m6", "m7"};
  for (int i = 0; i < kArmDof; ++i) {
    const int j = require(m, mjOBJ_JOINT, joints[i]);
    if (m->jnt_type[j] != mjJNT_HINGE)
      throw std::invalid_argument(std::string("joint ") + joints[i] + " must be a hinge");
    idx.arm_qpos[i] = static_cast<int>(m->jnt_qposadr[j]);
    idx.arm_dof[i] = static_cast<int>(m->jnt_dofadr[j]);
    const int a = require(m, mjOBJ_ACTUATOR, motors[i]);
    if (m->actuator_trnid[2 * a] != j)
      throw std::invalid_argument(std::string("actuator ") + motors[i] + " must drive " + joints[i]);
    idx.arm_actuator[i] = a;
  }
  idx.tool_body = require(m, mjOBJ_BODY, "screwdriver");
  idx.ft_site = require(m, mjOBJ_SITE, "ft");
  idx.tip_site = require(m, mjOBJ_SITE, "tip");
  const int fs = require(m, mjOBJ_SENSOR, "ft_force");
  const int ts = require(m, mjOBJ_SENSOR, "ft_torque");
  if (m->sensor_type[fs] != mjSENS_FORCE || m->sensor_type[ts] != mjSENS_TORQUE)
    throw std::invalid_argument("sensors ft_force / ft_torque must be force / torque sensors");
  idx.ft_force_adr = static_cast<int>(m->sensor_adr[fs]);
  idx.ft_torque_adr = static_cast<int>(m->sensor_adr[ts]);
  idx.screw_body = mj_name2id(m, mjOBJ_BODY, "screw");
  if (idx.screw_body >= 0) {
    const int jnt = static_cast<int>(m->body_jntadr[idx.screw_body]);
    if (jnt >= 0 && m->jnt_type[jnt] == mjJNT_FREE) idx.screw_qpos = static_cast<int>(m->jnt_qposadr[jnt]);
  }
  const int fp = find_plugin_instance(m, kFrictionPluginName);
  if (fp >= 0) idx.friction_state = static_cast<int>(m->plugin_stateadr[fp]);
  return idx;
}

Vector6 ToolGravity::static_reading(const Matrix3& R_WA) const {
  const Vector3 support_A = -mass * (R_WA.transpose() * gravity_W);
  Vector6 F;
  F.head<3>() = support_A;
  F.tail<3>() = com_A.cross(support_A);
  return F;
}

MujocoAdapter::MujocoAdapter(const mjModel* m)
    : index_(SceneIndex::resolve(m)),
      fullM_(static_cast<size_t>(m->nv * m->nv)),
      jac_(static_cast<size_t>(6 * m->nv)),
      jacdot_(static_cast<size_t>(6 * m->nv)) {
  // Tool mass and centre of mass in {a}, from the model at its reference configuration.
  std::unique_ptr<mjData, void (*)(mjData*)> d(mj_makeData(m), mj_deleteData);
  if (!d) throw std::runtime_error("mj_makeData failed");
  mj_kinematics(m, d.get());
  mj_comPos(m, d.get());
  const int b = index_.tool_body;
  gravity_.mass = m->body_subtreemass[b];
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_WA(d->site_xmat + 9 * index_.ft_site);
  const Eigen::Map<const Vector3> p_WA(d->site_xpos + 3 * index_.ft_site);
  const Eigen::Map<const Vector3> c_W(d->subtree_com + 3 * b);
  gravity_.com_A = R_WA.transpose() * (c_W - p_WA);
  gravity_.gravity_W = Eigen::Map<const Vector3>(m->opt.gravity);
  for (int i = 0; i < kArmDof; ++i) {
    const int a = index_.arm_actuator[i];
    const int j = static_cast<int>(m->actuator_trnid[2 * a]);
    q_min_[i] = m->jnt_range[2 * j];
    q_max_[i] = m->jnt_range[2 * j + 1];
    tau_max_[i] = m->actuator_ctrllimited[a] ? m->actuator_ctrlrange[2 * a + 1] : 1e300;
  }
}

void MujocoAdapter::read_robot(const mjModel* m, const mjData* kd, RobotState& s) {
  const int nv = static_cast<int>(m->nv);
  for (int i = 0; i < kArmDof; ++i) {
    s.q[i] = kd->qpos[index_.arm_qpos[i]];
    s.qd[i] = kd->qvel[index_.arm_dof[i]];
    s.bias[i] = kd->qfrc_bias[index_.arm_dof[i]];
  }
  s.q_min = q_min_;
  s.q_max = q_max_;
  s.tau_max = tau_max_;
  mj_fullM(m, kd, fullM_.data());
  for (int i = 0; i < kArmDof; ++i)
    for (int j = 0; j < kArmDof; ++j) s.M(i, j) = fullM_[index_.arm_dof[i] * nv + index_.arm_dof[j]];

  // tip frame {t} and control point {p}
  const int ts = index_.tip_site;
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_WT(kd->site_xmat + 9 * ts);
  const Eigen::Map<const Vector3> p_WT(kd->site_xpos + 3 * ts);
  s.R_WP = R_WT;
  s.p_WP = p_WT + R_WT * p_TP_T_;
  mj_jac(m, kd, jac_.data(), jac_.data() + 3 * nv, s.p_WP.data(), index_.tool_body);
  mj_jacDot(m, kd, jacdot_.data(), jacdot_.data() + 3 * nv, s.p_WP.data(), index_.tool_body);
  Eigen::Matrix<double, 6, 1> jdqd = Eigen::Matrix<double, 6, 1>::Zero();
  for (int r = 0; r < 6; ++r) {
    for (int i = 0; i < kArmDof; ++i) {
      const int dof = index_.arm_dof[i];
      s.J_WP(r, i) = jac_[r * nv + dof];
      jdqd[r] += jacdot_[r * nv + dof] * s.qd[i];
    }
  }
  s.Jdot_qd_WP = jdqd;
  s.V_WP = s.J_WP * s.qd;

  // F/T sensor frame {a}
  const int fs = index_.ft_site;
  s.R_WA = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(kd->site_xmat + 9 * fs);
  s.p_WA = Eigen::Map<const Vector3>(kd->site_xpos + 3 * fs);
}

Vector6 MujocoAdapter::read_raw_wrench(const mjData* d) const {
  const int fs = index_.ft_site;
  // (copied into plain Eigen types, as RobotState holds them: the same arithmetic as before)
  const Matrix3 R_WA = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * fs);
  const Vector3 p_WA = Eigen::Map<const Vector3>(d->site_xpos + 3 * fs);
  Vector6 F_raw_A;
  F_raw_A.head<3>() = Eigen::Map<const Vector3>(d->sensordata + index_.ft_force_adr);
  F_raw_A.tail<3>() = Eigen::Map<const Vector3>(d->sensordata + index_.ft_torque_adr);
  if (index_.friction_state >= 0) {
    // friction on the tool, [f; tau about the tool body's origin] in {w}, moved to {a}
    const mjtNum* w = d->plugin_state + index_.friction_state;
    const Vector3 f_W(w[0], w[1], w[2]);
    const Vector3 tau_O_W(w[3], w[4], w[5]);
    const Eigen::Map<const Vector3> p_WO(d->xpos + 3 * index_.tool_body);
    const Vector3 tau_A_W = tau_O_W + (p_WO - p_WA).cross(f_W);
    F_raw_A.head<3>() -= R_WA.transpose() * f_W;
    F_raw_A.tail<3>() -= R_WA.transpose() * tau_A_W;
  }
  return F_raw_A;
}

Vector6 MujocoAdapter::compensate(const Vector6& F_raw_A, const Matrix3& R_WA) const {
  return -(F_raw_A - gravity_.static_reading(R_WA));
}

void MujocoAdapter::read(const mjModel* m, const mjData* d, RobotState& s) {
  s.time = d->time;
  const Vector6 w_true = read_raw_wrench(d);
  const mjData* kd = d;  // the data the robot model is evaluated on
  if (sensor_.active()) {
    // one sample per distinct time; going back in time (a reset) restarts the sensor
    if (!sensor_sampled_ || d->time != sensor_time_) {
      if (sensor_sampled_ && d->time < sensor_time_) sensor_.restart();
      sensor_.sample_wrench(w_true);
      sensor_.sample_joints();
      sensor_time_ = d->time;
      sensor_sampled_ = true;
    }
    if (sensor_.encoder_active()) {
      mjData* e = encoder_data_.get();
      mju_copy(e->qpos, d->qpos, static_cast<int>(m->nq));
      mju_copy(e->qvel, d->qvel, static_cast<int>(m->nv));
      if (m->nmocap > 0) {
        mju_copy(e->mocap_pos, d->mocap_pos, static_cast<int>(3 * m->nmocap));
        mju_copy(e->mocap_quat, d->mocap_quat, static_cast<int>(4 * m->nmocap));
      }
      for (int i = 0; i < kArmDof; ++i) {
        e->qpos[index_.arm_qpos[i]] += sensor_.joint_error_q()[i];
        e->qvel[index_.arm_dof[i]] += sensor_.joint_error_qd()[i];
      }
      // the position and velocity stages the robot model needs (no collision, no sensors)
      mj_kinematics(m, e);
      mj_comPos(m, e);
      mj_tendon(m, e);
      mj_makeM(m, e);
      mj_comVel(m, e);
      mj_rne(m, e, 0, e->qfrc_bias);
      kd = e;
    }
  }
  read_robot(m, kd, s);
  s.F_raw_A = sensor_.ft_active() ? sensor_.output() : w_true;
  s.F_ext_A = compensate(s.F_raw_A, s.R_WA) - wrench_offset_A_;
  const Vector3 f_W = s.R_WA * s.F_ext_A.head<3>();
  // moment transfer from {a} to {p}: tau_P = tau_A + (p_A - p_P) x f
  s.F_ext_P_W.head<3>() = f_W;
  s.F_ext_P_W.tail<3>() = s.R_WA * s.F_ext_A.tail<3>() + (s.p_WA - s.p_WP).cross(f_W);

  // perfect-sensor values, for logging and scoring
  if (kd == d && !sensor_.ft_active() && wrench_offset_A_.isZero(0.0)) {
    truth_F_ext_A_ = s.F_ext_A;
    truth_p_WP_ = s.p_WP;
  } else {
    const Matrix3 R_WA = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * index_.ft_site);
    truth_F_ext_A_ = compensate(w_true, R_WA);
    const int ts = index_.tip_site;
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> R_WT(d->site_xmat + 9 * ts);
    truth_p_WP_ = Eigen::Map<const Vector3>(d->site_xpos + 3 * ts) + R_WT * p_TP_T_;
  }
}

void MujocoAdapter::read_truth(const mjData* d, SceneTruth& t) const {
  t.F_ext_A = truth_F_ext_A_;
  t.p_WP = truth_p_WP_;
  if (index_.friction_state >= 0) {
    const mjtNum* w = d->plugin_state + index_.friction_state;
    t.F_contact_W = Vector3(w[0] + w[6], w[1] + w[7], w[2] + w[8]);
  }
  if (index_.screw_body < 0) return;
  t.p_WS = Eigen::Map<const Vector3>(d->xpos + 3 * index_.screw_body);
  t.quat_WS = Eigen::Map<const Eigen::Vector4d>(d->xquat + 4 * index_.screw_body);
}

void MujocoAdapter::set_sensor_model(const mjModel* m, const SensorParams& params, double sample_period,
                                     std::uint64_t seed) {
  SensorModel model;
  model.configure(params, sample_period, seed);  // throws before anything changes
  if (model.encoder_active() && !encoder_data_) {
    encoder_data_.reset(mj_makeData(m));
    if (!encoder_data_) throw std::runtime_error("mj_makeData failed");
  }
  sensor_ = std::move(model);
  sensor_sampled_ = false;
}

void MujocoAdapter::clear_sensor_model() {
  sensor_.clear();
  sensor_sampled_ = false;
  encoder_data_.reset();
}

}  // namespace screwsim
