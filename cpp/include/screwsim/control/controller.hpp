// The controller interface the runner calls once per control tick, and the two first
// controllers that prove the loop. Controllers see RobotState only (no MuJoCo).
#pragma once

#include <string>

#include "screwsim/notation.hpp"
#include "screwsim/sim/robot_state.hpp"

namespace screwsim {

inline constexpr int kAuxSize = 8;  // controller values logged beside the state

class Controller {
 public:
  virtual ~Controller() = default;
  // Called at the first tick of a phase, before the first compute().
  virtual void reset(const RobotState& /*s*/) {}
  // Joint torques for this tick (N m). dt is the control period (s).
  virtual void compute(const RobotState& s, double dt, Eigen::Ref<Vector7> tau) = 0;
  // Up to kAuxSize values to log (e.g. force errors); returns how many were written.
  virtual int aux(double* /*out*/) const { return 0; }
  virtual std::string name() const = 0;
};

// Joint-space PD with model-based gravity and Coriolis compensation:
//   tau = Kp (q_ref - q) - Kd qd + C(q, qd) qd + N(q)
// Inputs: RobotState q, qd, bias. Output: tau. Gains are validated (finite, >= 0).
class JointPDController final : public Controller {
 public:
  JointPDController(const Vector7& q_ref, const Vector7& kp, const Vector7& kd);
  void compute(const RobotState& s, double dt, Eigen::Ref<Vector7> tau) override;
  std::string name() const override { return "joint_pd"; }
  const Vector7& q_ref() const { return q_ref_; }

 private:
  Vector7 q_ref_, kp_, kd_;
};

// Task-space PD holding the control point {p} at a pose, with gravity/Coriolis compensation
// and joint damping in the null space of J:
//   F = [Kp_lin (p_ref - p) - Kd_lin v ;  Kp_rot e_R - Kd_rot w],  e_R = log(R_ref R^T)
//   tau = J^T F + (I - J^T J^+T) (-D_null qd) + C(q, qd) qd + N(q)
// Gains are stiffnesses (N/m, N m/rad) and dampings (N s/m, N m s/rad), validated >= 0.
class PoseHoldController final : public Controller {
 public:
  PoseHoldController(const Vector3& p_ref_W, const Matrix3& R_ref_W, double kp_lin, double kd_lin,
                     double kp_rot, double kd_rot, double d_null);
  void compute(const RobotState& s, double dt, Eigen::Ref<Vector7> tau) override;
  int aux(double* out) const override;
  std::string name() const override { return "pose_hold"; }

 private:
  Vector3 p_ref_;
  Matrix3 R_ref_;
  double kp_lin_, kd_lin_, kp_rot_, kd_rot_, d_null_;
  Vector6 error_ = Vector6::Zero();
};

// Rotation error vector e with exp([e]x) = R_target R^T (axis-angle, in the world frame).
Vector3 rotation_error(const Matrix3& R_target, const Matrix3& R);

}  // namespace screwsim
