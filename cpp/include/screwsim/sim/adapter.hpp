// The one layer that reads MuJoCo: resolves the scene's names once, then fills a RobotState
// from mjData every control tick without allocating.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "screwsim/notation.hpp"
#include "screwsim/sim/robot_state.hpp"
#include "screwsim/sim/sensor_model.hpp"

namespace screwsim {

// Indices of the scene's named elements in an mjModel (resolved once).
struct SceneIndex {
  int arm_qpos[kArmDof];    // qpos address of j1..j7
  int arm_dof[kArmDof];     // dof address of j1..j7
  int arm_actuator[kArmDof];
  int tool_body = -1;       // "screwdriver": the body below the F/T measuring plane
  int ft_site = -1;         // "ft" = frame {a}
  int tip_site = -1;        // "tip" = frame {t}
  int ft_force_adr = -1;    // sensordata address of the force sensor (3)
  int ft_torque_adr = -1;   // sensordata address of the torque sensor (3)
  int screw_body = -1;      // -1 when the scene has no screw
  int screw_qpos = -1;      // qpos address of the screw's free joint, -1 if none
  int friction_state = -1;  // plugin_state address of screwsim.friction's tool wrench, -1 if none

  // Throws std::invalid_argument naming the missing element.
  static SceneIndex resolve(const mjModel* m);
};

// Gravity compensation of the F/T reading (paper II-A): the tool below the measuring plane
// has mass m_tool and centre of mass c (in {a}). Held still with no contact, the sensor reads
// the support of that weight, F_static_A = [-m R_AW g; c x (-m R_AW g)]. The external wrench
// on the tool is then rho_a = -(F_raw_A - F_static_A).
struct ToolGravity {
  double mass = 0.0;                     // kg
  Vector3 com_A = Vector3::Zero();       // m, in {a}
  Vector3 gravity_W{0.0, 0.0, -9.81};    // m/s^2
  Vector6 static_reading(const Matrix3& R_WA) const;
};

class MujocoAdapter {
 public:
  // m must outlive the adapter. Computes the tool's mass and CoM from the model.
  explicit MujocoAdapter(const mjModel* m);

  const SceneIndex& index() const { return index_; }
  const ToolGravity& tool_gravity() const { return gravity_; }
  void set_tool_gravity(const ToolGravity& g) { gravity_ = g; }

  // Control point {p}: offset from the tip site, expressed in {t} (m).
  void set_control_point(const Vector3& p_TP_T) { p_TP_T_ = p_TP_T; }
  const Vector3& control_point() const { return p_TP_T_; }

  // Tare of the F/T signal, in {a}: subtracted from the compensated wrench rho_a that
  // controllers and monitors see (a real F/T sensor is zeroed before a contact task; its
  // bias and drift are constant in its own frame). Zero by default; the truth is untouched.
  void set_wrench_offset(const Vector6& F_A) { wrench_offset_A_ = F_A; }
  const Vector6& wrench_offset() const { return wrench_offset_A_; }

  // Fill `s` from d. Requires d's position and velocity stages (e.g. after mj_step1 or
  // mj_forward); the force/torque sensors hold the values of the last acceleration stage.
  // F_raw_A is what a physical sensor reads: MuJoCo's force/torque sensors, minus the
  // friction wrench that screwsim.friction applied to the tool as generalized forces
  // (which MuJoCo's sensors cannot see; see plugins.hpp).
  //
  // With a sensor model (set_sensor_model), the F/T reading and the joint state in `s` are the
  // corrupted ones, and everything derived from them is too: the gravity compensation uses the
  // measured R_WA, and with encoder noise the whole robot model (kinematics, J, M, bias) is
  // evaluated at the measured (q, qd) on a private mjData. The sensor is sampled once per
  // distinct d->time: reading twice at the same time gives the same sample, and a time earlier
  // than the last sample's (a reset) restarts the sensor model from its seed.
  void read(const mjModel* m, const mjData* d, RobotState& s);
  // The screw's pose from d, and the perfect-sensor wrench and control point of the last read().
  void read_truth(const mjData* d, SceneTruth& t) const;

  // Sensor faults on the F/T and encoder signals (sensor_model.hpp), sampled every
  // sample_period (the control period). Validates (std::invalid_argument); allocates here only.
  void set_sensor_model(const mjModel* m, const SensorParams& params, double sample_period, std::uint64_t seed);
  void clear_sensor_model();
  const SensorModel& sensor_model() const { return sensor_; }

 private:
  void read_robot(const mjModel* m, const mjData* kd, RobotState& s);  // all but time and F/T
  Vector6 read_raw_wrench(const mjData* d) const;                        // true raw reading
  Vector6 compensate(const Vector6& F_raw_A, const Matrix3& R_WA) const; // rho_a

  SceneIndex index_;
  ToolGravity gravity_;
  Vector3 p_TP_T_ = Vector3::Zero();
  Vector6 wrench_offset_A_ = Vector6::Zero();
  std::vector<mjtNum> fullM_;   // nv x nv
  std::vector<mjtNum> jac_;     // 6 x nv (jacp then jacr)
  std::vector<mjtNum> jacdot_;  // 6 x nv
  Vector7 q_min_, q_max_, tau_max_;

  SensorModel sensor_;
  double sensor_time_ = 0.0;     // d->time of the last sample
  bool sensor_sampled_ = false;  // a sample exists since configure
  std::unique_ptr<mjData, void (*)(mjData*)> encoder_data_{nullptr, mj_deleteData};  // at (q~, qd~)
  Vector6 truth_F_ext_A_ = Vector6::Zero();
  Vector3 truth_p_WP_ = Vector3::Zero();
};

}  // namespace screwsim
