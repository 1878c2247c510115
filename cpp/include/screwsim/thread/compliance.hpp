// Load distribution over the engaged turns: the axial compliance of the screw's shank and of
// the tapped part in series with each turn's flank contact (Sopwith 1948, "The distribution of
// load in screw threads", Proc. IMechE 159; Yamamoto 1980, "The theory of screw threads and
// its application"; the bolt- and nut-body resiliences of VDI 2230 part 1).
//
// A rigid screw in a rigid hole loads every turn alike. Here the screw's core is a bar of
// stress area A_s and the tapped part a bar of area A_n, both of modulus E, joined to each
// other along the engagement by the flank contacts. With z the depth below the hole's entry
// face (the loaded end: the head bears on the clamped part there, and the part's face bears
// on the clamped part), T(z) the axial force that the thread deeper than z exerts on the screw
// (the screw's tension, and the part's compression, at depth z), the screw's core stretches
// and the part compresses, so that the screw's flank at depth z moves, relative to the part's
// flank at the same depth, by
//   u(z) = (1 / (E A_s) + 1 / (E A_n)) int_0^z T(z') dz'     along h_z (into the hole),
// zero at the entry face (the datum: the rigid pose is the screw's pose there). The move
// relieves the flanks that carry the load: an element P (model.hpp) of area A_P whose axial
// force on the screw is a_P (along h_z) loses sign(a_P) u(z_P) Dr of its area, Dr = c1 - c2_h
// the radial height of a loaded flank strip (a strip of axial width delta has the area
// Dr delta), so its normal force scales by
//   s_P = max(0, 1 - sign(a_P) Dr u(z_P) / A_P),
// which is linear in u: a'_P = a_P - kappa_P u(z_P), kappa_P = |a_P| Dr / A_P the element's
// axial contact stiffness. That is the classical series-spring system (one spring per element
// between the two bars); discretized with nodes every h = p / 4 along z (node 0 the entry
// face, u = 0), hat functions for u and for the elements' loads, it is tridiagonal and solved
// exactly (Thomas) per wrench. Elements that would lose contact (s_P < 0) are dropped and the
// system solved again (an active set, at most kComplianceSweeps solves).
//
// The areas, from the thread geometry the model has (ISO 898-1's stress area for the screw):
//   A_s = pi/4 ((d2 + d3) / 2)^2,  d2 = c1 + c2 the profile's pitch diameter (where tooth and
//         groove are equally wide), d3 = 2 c2 the root diameter;
//   A_n = pi (R_o^2 - r_2h^2), r_2h = (c1_h + c2_h) / 2 the hole's pitch radius and R_o the
//         part's outer radius: ThreadSettings::part_outer_radius, by default 1.6 c1 (half
//         the width across flats of an ISO 4032 hex nut, about 1.6 d).
// Continuous limit (the NumPy reference, screwsim.reference.turn_load): with k_l the flanks'
// axial stiffness per unit depth and beta^2 = (1/(E A_s) + 1/(E A_n)) k_l, the load per unit
// depth over an engagement of length L is q(z) ~ cosh(beta (L - z)) (Sopwith's solution).
#pragma once

namespace screwsim::thread {

inline constexpr double kSteelModulus = 210.0e9;    // E (Pa), steel
inline constexpr double kPartOuterScale = 1.6;      // default R_o / c1
inline constexpr int kComplianceNodesPerPitch = 4;  // p / h
inline constexpr int kComplianceSweeps = 4;         // active-set solves, at most

}  // namespace screwsim::thread
