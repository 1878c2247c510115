// screwsim — notation shared by every header (the long form is NOTATION.md).
//
// Units: SI everywhere (m, rad, N, N·m, s, kg).
//
// Frames (monogram notation as in Drake):
//   {w} world = robot base, z up          {a} F/T sensor (site "ft"), z along the tool axis
//   {t} tool tip (site "tip")             {p} control point ("TCP"): a fixed point of the tool,
//                                              orientation of {t}
//   {s} screw: on its axis at the shank's end, z towards the head, x along the slot
//   {h} hole: centre of the hole's entry plane, z into the hole
//   {c} contact frame at an edge          {d} insertion frame at the tip point (paper II-C)
//
//   X_AB     pose of frame B in frame A (Eigen::Isometry3d or 4x4)
//   R_AB     rotation of B in A;  p_AoBo_A  position of Bo from Ao, expressed in A
//   V_AB_C   twist [v; w] of B relative to A, expressed in C (6-vector, linear first)
//   F_B_A    wrench [f; tau] applied on body B, expressed in A, torque about B's origin
//
// 6-vectors are [linear; angular]: wrenches [fx fy fz tx ty tz], twists [vx vy vz wx wy wz].
// Joint vectors are the arm's 7 joints j1..j7 in order.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace screwsim {

inline constexpr int kArmDof = 7;

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Vector7 = Eigen::Matrix<double, kArmDof, 1>;
using Matrix3 = Eigen::Matrix3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix7 = Eigen::Matrix<double, kArmDof, kArmDof>;
using Matrix67 = Eigen::Matrix<double, 6, kArmDof>;
using Matrix76 = Eigen::Matrix<double, kArmDof, 6>;
using Isometry3 = Eigen::Isometry3d;

}  // namespace screwsim
