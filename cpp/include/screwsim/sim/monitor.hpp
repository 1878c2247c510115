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

}  // namespace screwsim
