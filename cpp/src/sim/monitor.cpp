#include "screwsim/sim/monitor.hpp"

#include <algorithm>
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

JointVelocityMonitor::JointVelocityMonitor(std::string label, const Vector7& limits)
    : Monitor(std::move(label)), limits_(limits) {
  for (int i = 0; i < kArmDof; ++i) {
    if (!std::isfinite(limits[i]) || limits[i] <= 0.0)
      throw std::invalid_argument("limits must be finite and > 0, got " + std::to_string(limits[i]) +
                                  " at index " + std::to_string(i));
  }
}

bool JointVelocityMonitor::check(const RobotState& s) {
  for (int i = 0; i < kArmDof; ++i) {
    if (std::abs(s.qd[i]) > limits_[i]) return true;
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

namespace {

double low_pass_alpha(double cutoff_hz, double dt) {
  if (!std::isfinite(cutoff_hz) || cutoff_hz <= 0.0)
    throw std::invalid_argument("cutoff_hz must be finite and > 0, got " + std::to_string(cutoff_hz));
  if (!std::isfinite(dt) || dt <= 0.0) throw std::invalid_argument("dt must be finite and > 0");
  return 1.0 - std::exp(-2.0 * M_PI * cutoff_hz * dt);
}

void check_ticks(const char* name, int n, int low) {
  if (n < low)
    throw std::invalid_argument(std::string(name) + " must be >= " + std::to_string(low) + ", got " +
                                std::to_string(n));
}

}  // namespace

ForceDirectionMonitor::ForceDirectionMonitor(std::string label, double angle, double min_force,
                                             double cutoff_hz, int settle_ticks, int hold_ticks,
                                             const Vector3& reference_W, double dt)
    : Monitor(std::move(label)), angle_(angle), min_force_(min_force),
      alpha_(low_pass_alpha(cutoff_hz, dt)), settle_ticks_(settle_ticks), hold_ticks_(hold_ticks),
      given_reference_(reference_W) {
  if (!std::isfinite(angle) || angle <= 0.0 || angle >= M_PI)
    throw std::invalid_argument("angle must be in (0, pi), got " + std::to_string(angle));
  if (!std::isfinite(min_force) || min_force < 0.0)
    throw std::invalid_argument("min_force must be finite and >= 0, got " + std::to_string(min_force));
  check_ticks("settle_ticks", settle_ticks, 0);
  check_ticks("hold_ticks", hold_ticks, 1);
  if (!reference_W.allFinite()) throw std::invalid_argument("reference must be finite");
  if (reference_W.norm() == 0.0 && settle_ticks == 0)
    throw std::invalid_argument("give a reference direction or settle_ticks >= 1");
}

void ForceDirectionMonitor::reset(const RobotState& s) {
  filtered_ = s.F_ext_P_W.head<3>();
  sum_.setZero();
  ticks_ = count_ = 0;
  angle_now_ = 0.0;
  const double n = given_reference_.norm();
  reference_ = n > 0.0 ? Vector3(given_reference_ / n) : Vector3::Zero();
}

bool ForceDirectionMonitor::check(const RobotState& s) {
  filtered_ += alpha_ * (s.F_ext_P_W.head<3>() - filtered_);
  const double f = filtered_.norm();
  ++ticks_;
  if (ticks_ <= settle_ticks_) {
    if (f > 0.0) sum_ += filtered_ / f;
    if (ticks_ == settle_ticks_ && given_reference_.norm() == 0.0) {
      const double n = sum_.norm();
      reference_ = n > 0.0 ? Vector3(sum_ / n) : Vector3::UnitZ();
    }
    return false;
  }
  if (f < min_force_) {
    count_ = 0;
    return false;
  }
  angle_now_ = std::acos(std::clamp(reference_.dot(filtered_ / f), -1.0, 1.0));
  count_ = angle_now_ > angle_ ? count_ + 1 : 0;
  return count_ >= hold_ticks_;
}

ForceTiltMonitor::ForceTiltMonitor(std::string label, const Vector3& toward_W, double angle,
                                   double min_force, double cutoff_hz, int hold_ticks, double dt)
    : Monitor(std::move(label)), toward_(toward_W), angle_(angle), min_force_(min_force),
      alpha_(low_pass_alpha(cutoff_hz, dt)), hold_ticks_(hold_ticks) {
  const double n = toward_W.norm();
  if (!toward_W.allFinite() || n == 0.0) throw std::invalid_argument("toward must be finite and non-zero");
  toward_ /= n;
  if (!std::isfinite(angle) || angle <= -M_PI / 2 || angle >= M_PI / 2)
    throw std::invalid_argument("angle must be in (-pi/2, pi/2), got " + std::to_string(angle));
  if (!std::isfinite(min_force) || min_force < 0.0)
    throw std::invalid_argument("min_force must be finite and >= 0, got " + std::to_string(min_force));
  check_ticks("hold_ticks", hold_ticks, 1);
}

void ForceTiltMonitor::reset(const RobotState& s) {
  filtered_ = s.F_ext_P_W.head<3>();
  count_ = 0;
  tilt_ = 0.0;
}

bool ForceTiltMonitor::check(const RobotState& s) {
  filtered_ += alpha_ * (s.F_ext_P_W.head<3>() - filtered_);
  const double f = filtered_.norm();
  if (f < min_force_) {
    count_ = 0;
    return false;
  }
  tilt_ = std::asin(std::clamp(filtered_.dot(toward_) / f, -1.0, 1.0));
  count_ = tilt_ > angle_ ? count_ + 1 : 0;
  return count_ >= hold_ticks_;
}

ContactLossMonitor::ContactLossMonitor(std::string label, double threshold, double cutoff_hz,
                                       int settle_ticks, int hold_ticks, double dt)
    : Monitor(std::move(label)), threshold_(threshold), alpha_(low_pass_alpha(cutoff_hz, dt)),
      settle_ticks_(settle_ticks), hold_ticks_(hold_ticks) {
  if (!std::isfinite(threshold) || threshold < 0.0)
    throw std::invalid_argument("threshold must be finite and >= 0, got " + std::to_string(threshold));
  check_ticks("settle_ticks", settle_ticks, 0);
  check_ticks("hold_ticks", hold_ticks, 1);
}

void ContactLossMonitor::reset(const RobotState& s) {
  filtered_ = s.F_ext_P_W.head<3>();
  ticks_ = count_ = 0;
}

bool ContactLossMonitor::check(const RobotState& s) {
  filtered_ += alpha_ * (s.F_ext_P_W.head<3>() - filtered_);
  if (++ticks_ <= settle_ticks_) return false;
  count_ = filtered_.norm() < threshold_ ? count_ + 1 : 0;
  return count_ >= hold_ticks_;
}

}  // namespace screwsim
