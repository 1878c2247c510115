// Null-space joint-limit avoidance, paper III-C:
//
//   V(q) = k sum_i (q_i - (q_min_i + q_max_i) / 2)^2,      grad V = 2 k (q - q_mid)
//   tau_null = P (-grad V - d qd)
//
// P = (I - J^+ J) is the paper's projector; it leaks: J M^-1 tau_null != 0, i.e. the posture
// term accelerates the task. P = (I - J^T Jbar^T), Jbar = M^-1 J^T Lambda, is dynamically
// consistent (J M^-1 tau_null = 0 exactly) and the default (task_space.hpp). The joint damping d
// damps the self-motion, which the task law leaves undamped; the posture term can be switched
// off alone (posture = false) keeping the damping.
// Units: k N m / rad^2 (grad V in N m), d N m s / rad.
#pragma once

#include <string>

#include "screwsim/control/task_space.hpp"
#include "screwsim/notation.hpp"
#include "screwsim/sim/robot_state.hpp"

namespace screwsim {

struct NullSpaceParams {
  bool posture = true;  // the joint-limit potential on/off
  double k = 10.0;      // N m / rad^2 (not given in the paper; see CONTROL.md)
  double d = 2.0;       // N m s / rad
  NullSpaceProjector projector = NullSpaceProjector::kDynamicallyConsistent;

  void validate(const std::string& prefix) const;  // k, d finite and >= 0
};

// grad V = 2 k (q - q_mid), N m.
Vector7 joint_limit_potential_gradient(const Vector7& q, const Vector7& q_min, const Vector7& q_max, double k);

// tau_null for the state, given the tick's factorizations t (t.have_pinv needed for the paper
// projector).
Vector7 null_space_torque(const NullSpaceParams& p, const RobotState& s, const TaskSpaceTerms& t);

}  // namespace screwsim
