#include "screwsim/sim/monitor.hpp"

#include <cmath>
#include <stdexcept>

namespace screwsim {

WrenchThresholdMonitor::WrenchThresholdMonitor(std::string label, WrenchSignal signal, int component,
                                               double threshold, bool above, int hold_ticks)
    : Monitor(std::move(label)), signal_(signal), component_(component), threshold_(threshold),
      above_(above), hold_ticks_(hold_ticks) {
  if (component < -2 || component > 5)
    throw std::invalid_argument("component must be in [-2, 5] (-1: |force|, -2: |torque|), got " +
                                std::to_string(component));
  if (!std::isfinite(threshold)) throw std::invalid_argument("threshold must be finite");
  if (hold_ticks < 1) throw std::invalid_argument("hold_ticks must be >= 1, got " + std::to_string(hold_ticks));
}

void WrenchThresholdMonitor::reset(const RobotState&) { count_ = 0; }

bool WrenchThresholdMonitor::check(const RobotState& s) {
  const Vector6& F = signal_ == WrenchSignal::kSensor ? s.F_ext_A : s.F_ext_P_W;
  double value;
  if (component_ == -1) value = F.head<3>().norm();
  else if (component_ == -2) value = F.tail<3>().norm();
  else value = F[component_];
  const bool hit = above_ ? value > threshold_ : value < threshold_;
  count_ = hit ? count_ + 1 : 0;
  return count_ >= hold_ticks_;
}

JointLimitMonitor::JointLimitMonitor(std::string label, double margin)
    : Monitor(std::move(label)), margin_(margin) {
  if (!std::isfinite(margin) || margin < 0.0)
    throw std::invalid_argument("margin must be finite and >= 0, got " + std::to_string(margin));
}

bool JointLimitMonitor::check(const RobotState& s) {
  for (int i = 0; i < kArmDof; ++i) {
    if (s.q[i] < s.q_min[i] + margin_ || s.q[i] > s.q_max[i] - margin_) return true;
  }
  return false;
}

TravelMonitor::TravelMonitor(std::string label, const Vector3& direction_W, double distance)
    : Monitor(std::move(label)), direction_(direction_W), distance_(distance) {
  if (!direction_W.allFinite()) throw std::invalid_argument("direction must be finite");
  const double n = direction_.norm();
  if (n > 0.0) direction_ /= n;
  if (!std::isfinite(distance) || distance <= 0.0)
    throw std::invalid_argument("distance must be finite and > 0, got " + std::to_string(distance));
}

void TravelMonitor::reset(const RobotState& s) { start_ = s.p_WP; }

bool TravelMonitor::check(const RobotState& s) {
  const Vector3 d = s.p_WP - start_;
  const double travel = direction_.squaredNorm() > 0.0 ? d.dot(direction_) : d.norm();
  return travel >= distance_;
}

}  // namespace screwsim
