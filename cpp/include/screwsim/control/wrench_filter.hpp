// First-order low-pass filter of the F/T wrench the force loops see:
//
//   y_k = y_{k-1} + alpha (u_k - y_{k-1}),    alpha = 1 - exp(-2 pi f_c dt)
//
// (the exact discretization of  T y' + y = u, T = 1 / (2 pi f_c), for u held over dt).
// f_c = 0 disables the filter (y = u). MuJoCo's friction makes the contact force of a sliding
// blade chatter tick to tick (MUJOCO-NOTES); the force servo, impedance, admittance and wrench
// feed-forward all use y. The first sample initializes y = u.
#pragma once

#include <cmath>

#include "screwsim/notation.hpp"

namespace screwsim {

struct WrenchFilterState {
  Vector6 y = Vector6::Zero();
  bool initialized = false;
};

inline const Vector6& filter_wrench(double cutoff_hz, double dt, const Vector6& u, WrenchFilterState& s) {
  if (cutoff_hz <= 0.0 || !s.initialized) {
    s.y = u;
    s.initialized = true;
    return s.y;
  }
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * cutoff_hz * dt);
  s.y += alpha * (u - s.y);
  return s.y;
}

}  // namespace screwsim
