// Exit monitors: evaluated every control tick on what a controller may know (RobotState);
// the first that triggers ends the phase with its label. They never see ground truth.
#pragma once

#include <string>

#include "screwsim/notation.hpp"
#include "screwsim/sim/robot_state.hpp"

namespace screwsim {

class Monitor {
 public:
  explicit Monitor(std::string label) : label_(std::move(label)) {}
  virtual ~Monitor() = default;
  virtual void reset(const RobotState& /*s*/) {}
  // True when the phase should end.
  virtual bool check(const RobotState& s) = 0;
  const std::string& label() const { return label_; }

 private:
  std::string label_;
};

// Which wrench signal a monitor looks at.
enum class WrenchSignal {
  kSensor,          // F_ext_A: rho_a in the sensor frame {a}
  kControlPointW,   // F_ext_P_W: in {w}, torque about the control point
};

// Triggers when a component of the external wrench (0..5), or the norm of its force (-1) or
// torque (-2) part, is above (or below) a threshold for `hold_ticks` consecutive ticks.
class WrenchThresholdMonitor final : public Monitor {
 public:
  WrenchThresholdMonitor(std::string label, WrenchSignal signal, int component, double threshold,
                         bool above, int hold_ticks);
  void reset(const RobotState& s) override;
  bool check(const RobotState& s) override;

 private:
  WrenchSignal signal_;
  int component_;
  double threshold_;
  bool above_;
  int hold_ticks_;
  int count_ = 0;
};

// Triggers when any joint comes within `margin` (rad) of a limit.
class JointLimitMonitor final : public Monitor {
 public:
  JointLimitMonitor(std::string label, double margin);
  bool check(const RobotState& s) override;

 private:
  double margin_;
};

// Triggers when any joint's measured speed |qd_i| exceeds limits_i (rad/s): the robot's own
// velocity supervision (the iiwa 14's data-sheet limits are screwsim.kinematics'
// JOINT_VELOCITY_LIMITS).
class JointVelocityMonitor final : public Monitor {
 public:
  JointVelocityMonitor(std::string label, const Vector7& limits);
  bool check(const RobotState& s) override;

 private:
  Vector7 limits_;
};

// Triggers when the control point has moved more than `distance` (m) from where the phase
// started, measured along `direction_W` (unit) or, if direction_W is zero, in any direction.
class TravelMonitor final : public Monitor {
 public:
  TravelMonitor(std::string label, const Vector3& direction_W, double distance);
  void reset(const RobotState& s) override;
  bool check(const RobotState& s) override;

 private:
  Vector3 direction_;
  double distance_;
  Vector3 start_ = Vector3::Zero();
};

// Edge detector (paper II-B.1): triggers when the direction of the contact force on the tool
// turns by more than `angle` (rad) away from its reference direction. The force is F_ext_P_W's
// force part, low-passed (first order, cut-off `cutoff_hz`). The reference is the mean filtered
// direction over the first `settle_ticks` ticks of the phase (nothing triggers before), or
// `reference_W` if given (non-zero). Ticks whose filtered force is below `min_force` (N) do not
// count (a lost contact has no direction). Triggers after `hold_ticks` consecutive ticks.
class ForceDirectionMonitor final : public Monitor {
 public:
  ForceDirectionMonitor(std::string label, double angle, double min_force, double cutoff_hz,
                        int settle_ticks, int hold_ticks, const Vector3& reference_W, double dt);
  void reset(const RobotState& s) override;
  bool check(const RobotState& s) override;
  // the reference direction and the current angle from it (for logging / decisions)
  const Vector3& reference() const { return reference_; }
  double current_angle() const { return angle_now_; }
  const Vector3& filtered_force() const { return filtered_; }

 private:
  double angle_, min_force_, alpha_;
  int settle_ticks_, hold_ticks_;
  Vector3 given_reference_;
  Vector3 reference_ = Vector3::Zero(), sum_ = Vector3::Zero(), filtered_ = Vector3::Zero();
  double angle_now_ = 0.0;
  int ticks_ = 0, count_ = 0;
};

// Edge detector without a reference window: while a tip slides on a surface, friction tilts
// the contact force *against* the motion; an edge or a wall in the way tilts it *forward*.
// Triggers when the filtered force leans towards `toward_W` (unit, e.g. the sliding direction)
// by more than `angle` (rad): asin(F.u / |F|) > angle, for `hold_ticks` ticks, ignoring ticks
// with |F| < min_force.
class ForceTiltMonitor final : public Monitor {
 public:
  ForceTiltMonitor(std::string label, const Vector3& toward_W, double angle, double min_force,
                   double cutoff_hz, int hold_ticks, double dt);
  void reset(const RobotState& s) override;
  bool check(const RobotState& s) override;
  double current_tilt() const { return tilt_; }

 private:
  Vector3 toward_;
  double angle_, min_force_, alpha_;
  int hold_ticks_;
  Vector3 filtered_ = Vector3::Zero();
  double tilt_ = 0.0;
  int count_ = 0;
};

// Triggers when the filtered force magnitude stays below `threshold` (N) for `hold_ticks`
// ticks after the first `settle_ticks` (a lost contact, e.g. the tip sliding off the head).
class ContactLossMonitor final : public Monitor {
 public:
  ContactLossMonitor(std::string label, double threshold, double cutoff_hz, int settle_ticks,
                     int hold_ticks, double dt);
  void reset(const RobotState& s) override;
  bool check(const RobotState& s) override;

 private:
  double threshold_, alpha_;
  int settle_ticks_, hold_ticks_;
  Vector3 filtered_ = Vector3::Zero();
  int ticks_ = 0, count_ = 0;
};

}  // namespace screwsim
