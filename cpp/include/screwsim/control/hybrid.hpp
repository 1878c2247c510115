// Hybrid task-space controller: each of the six axes of a world-fixed task frame {f} ({w}, {s},
// {h}, {c} or {d}) under position (eq. 1), impedance (eq. 2-3), force (II-B.1) or admittance
// (III-B) control, with the pitch coupling of eq. (4) and null-space joint-limit avoidance
// (III-C). Paper eq. (3) in the frame {f}, R~ = diag(R_WF, R_WF), with a commanded task
// acceleration a_F and a commanded task wrench W_F (both in {f}):
//
//   tau = M J^+ (R~ a_F - Jdot qd) + J^T R~ W_F + C qd + N + tau_null          (paper form)
//   tau = J^T (Lambda (R~ a_F - Jdot qd) + R~ W_F) + C qd + N + tau_null        (operational space)
//
// where per axis i of the task coordinates x (3 positions of {p} in {f}, then 3 orientation
// coordinates, task_space.hpp), with e = x_ref - x and rho the filtered wrench on the tool:
//
//   position:    a_i = xdd_ref + kv ed + kp e + ki int(e)                W_i = -rho_i
//   impedance:   a_i = xdd_ref + (k_d ed + k_s e + rho_i) / m_o          W_i = -rho_i
//   force:       a_i = xdd_ref + kv_f ed                                  W_i = f_cmd_i
//                f_cmd = f_d + kp_f f_e + ki_f int(f_e),  f_e = f_d + rho_i
//   admittance:  M_o edd + K_d ed + K_s e = f_i  (f: rho or a modelled wrench), then position
//                control of x_ref + e                                     W_i = -rho_i
//
// (W_i = -rho_i is the paper's "- J_a^T rho_a" feed-forward; it can be switched off per axis.)
//
// Inputs: RobotState (q, qd, M, bias, J_WP, Jdot_qd_WP, V_WP, pose of {p}, F_ext_P_W, limits).
// Output: joint torques, saturated to tau_max. Parameters (HybridParams) are validated and
// constant; everything that changes over a trial (integrals, admittance offsets, filter, last
// torque) lives in a HybridState, which consecutive phases share: the next phase keeps the
// integrals of axes whose frame and mode are unchanged, the filter, and blends away the jump
// between the last torque of the previous phase and its own first torque over blend_time.
// No allocation per tick.
//
// Aux values logged (runner.hpp columns aux0..aux7):
//   0..5  rho_F: the filtered wrench on the tool in {f} (what the force loops see), N, N m
//   6     |position error| in {f}, m        7  |orientation error|, rad
#pragma once

#include <array>
#include <memory>
#include <string>

#include "screwsim/control/admittance.hpp"
#include "screwsim/control/controller.hpp"
#include "screwsim/control/force_servo.hpp"
#include "screwsim/control/impedance.hpp"
#include "screwsim/control/null_space.hpp"
#include "screwsim/control/pose_servo.hpp"
#include "screwsim/control/task_space.hpp"
#include "screwsim/control/trajectory.hpp"
#include "screwsim/control/wrench_filter.hpp"

namespace screwsim {

enum class AxisMode : int { kPosition = 0, kImpedance = 1, kForce = 2, kAdmittance = 3 };
using AxisModes = std::array<AxisMode, 6>;
const char* axis_mode_name(AxisMode m);

// A wrench the admittance axes may use instead of the F/T reading, e.g. the thread model's
// modelled wrench (paper III-B). It is the wrench on the tool, in {w}, torque about {p}.
class WrenchEstimate {
 public:
  virtual ~WrenchEstimate() = default;
  virtual Vector6 wrench_P_W(const RobotState& s) = 0;
};

class ConstantWrenchEstimate final : public WrenchEstimate {
 public:
  explicit ConstantWrenchEstimate(const Vector6& F_P_W);
  Vector6 wrench_P_W(const RobotState&) override { return F_; }
  void set(const Vector6& F_P_W);
  const Vector6& get() const { return F_; }

 private:
  Vector6 F_;
};

struct HybridParams {
  TaskFrame frame;                      // {f} in {w}
  bool frame_at_control_point = false;  // {d}: {f} = pose of {p} when the phase starts
  AxisModes modes{AxisMode::kPosition, AxisMode::kPosition, AxisMode::kPosition,
                  AxisMode::kPosition, AxisMode::kPosition, AxisMode::kPosition};
  OrientationCoordinates orientation = OrientationCoordinates::kRotationVector;
  TaskDynamicsForm dynamics = TaskDynamicsForm::kOperationalSpace;

  PoseServoGains position;      // eq. (1)
  ImpedanceParams impedance;    // eq. (2)
  ForceServoGains force;        // II-B.1
  AdmittanceParams admittance;  // III-B
  bool admittance_uses_estimate = false;  // true: the WrenchEstimate given to the controller

  // Per axis: add the paper's "- J_a^T rho_a" (W_i = rho_i) on non-force axes. Impedance axes
  // need it for their target mass m_o to hold.
  std::array<bool, 6> wrench_feedforward{true, true, true, true, true, true};
  double force_filter_hz = 20.0;  // first-order low-pass of F_ext_P_W, Hz; 0 = raw (CONTROL.md)
  double screw_pitch = 0.0;       // m per turn; != 0 couples axis 2 to axis 5 (eq. 4)
  // The net wrench on the force axes (commanded + measured) accelerates the tool through
  // Lambda^-1 = J M^-1 J^T, which is not diagonal: in free space a force axis pressing 1 N
  // would also accelerate the motion axes (about 1 mm of sideways drift per 2 mm travelled on
  // the iiwa). true: the motion axes' accelerations subtract that coupling, so they do what
  // their laws say while a force axis moves (CONTROL.md, "decoupled force axes").
  bool decouple_force_axes = true;

  NullSpaceParams null_space;     // III-C
  double blend_time = 0.02;       // s, bumpless switch between phases; 0 = off
  double regularization = 1e-8;   // added to J M^-1 J^T before factorizing
  bool saturate = true;           // clamp torques to +-tau_max
  bool reset_integrals = false;   // start every integral at 0 (else they carry over, see reset)

  // Throws std::invalid_argument naming the parameter, e.g.
  // "impedance.m_o[2] must be finite and > 0, got 0".
  void validate() const;

  // Paper II-B.2: impedance on the translations of the contact frame {c}, orientation under
  // position control ("a virtual wall along the edge").
  static HybridParams virtual_wall(const TaskFrame& contact_frame);
};

// Everything that changes during a trial. One per trial, shared by its phases.
struct HybridState {
  // carried from phase to phase
  WrenchFilterState filter;
  PoseServoState pid;
  ForceServoState force;
  AdmittanceState admittance;
  Vector7 tau_last = Vector7::Zero();
  bool has_tau_last = false;
  bool has_integrators = false;
  TaskFrame integrator_frame;  // frame and modes the integrals above belong to
  AxisModes integrator_modes{};
  OrientationCoordinates integrator_orientation = OrientationCoordinates::kRotationVector;

  // this phase
  long ticks = 0;
  TaskFrame frame;                    // resolved {f}
  Vector3 p_0_F = Vector3::Zero();    // reference start pose in {f} (offset included)
  Matrix3 R_0_F = Matrix3::Identity();
  Vector6 force_0 = Vector6::Zero();  // applied wrench at the phase start, in {f}
  Vector7 blend_offset = Vector7::Zero();
  bool blending = false;
  long saturated_ticks = 0;
  double aux[kAuxSize] = {0, 0, 0, 0, 0, 0, 0, 0};

  // Forget everything (a new trial).
  void clear() { *this = HybridState(); }
};

class HybridController final : public Controller {
 public:
  // state: shared with the other phases of the trial (created if null). estimate: used by
  // admittance axes when params.admittance_uses_estimate (required then); not owned.
  HybridController(const HybridParams& params, const TaskTrajectory& trajectory,
                   std::shared_ptr<HybridState> state = nullptr, WrenchEstimate* estimate = nullptr);

  void reset(const RobotState& s) override;
  void compute(const RobotState& s, double dt, Eigen::Ref<Vector7> tau) override;
  int aux(double* out) const override;
  std::string name() const override { return "hybrid"; }

  const HybridParams& params() const { return params_; }
  const TaskTrajectory& trajectory() const { return trajectory_; }
  const std::shared_ptr<HybridState>& state() const { return state_; }

  // The reference pose at phase time t (s) in {f} (valid after reset()).
  void reference(double t, Vector3& p_F, Matrix3& R_F) const;

 private:
  const HybridParams params_;
  const TaskTrajectory trajectory_;
  std::shared_ptr<HybridState> state_;
  WrenchEstimate* estimate_;
  TaskSpaceTerms terms_;
};

}  // namespace screwsim
