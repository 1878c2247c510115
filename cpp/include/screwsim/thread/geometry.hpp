// Thread geometry of the paper's screw-hole model (Tang & Jia, III-A).
//
// A thread is a triangular element swept along a helix: in every axial half-plane the
// profile is a triangle wave of period p between the crest radius c1 (major) and the root
// radius c2 (minor). With u the axial coordinate along the part's own axis and theta the
// angle about it, the profile radius is
//
//   f(u - kappa theta),  kappa = p / (2 pi)  (the lead per radian),
//   f(w) = c1 - s |w - p round(w / p)|,  s = 2 (c1 - c2) / p  (|dr/du| on a flank),
//
// i.e. the crest helix is (c1 cos theta, c1 sin theta, kappa theta + n p): RIGHT-HANDED, for
// the screw in {s} and the hole in {h} alike. Both are right-handed frames, so the same
// formula describes a right-hand thread in both (a helix is right-handed from either end).
// Turning the screw clockwise seen from its head is a positive rotation about h_z (= -s_z);
// the screw then advances by kappa per radian along +h_z, into the hole.
//
// Thread start (the frames' x-axes):
//   {s}: the crest helix passes through (c1, 0, 0): the screw's x-axis points from its axis
//        to the crest at the tip plane u = 0.
//   {h}: the hole's major-radius helix (the bottom of its groove) passes through (c1_h, 0, 0):
//        the hole's x-axis points to where that helix crosses the entry plane.
// A concentric screw with s_x = h_x, s_z = -h_z and its tip at depth n p is centred in the
// free play (no contact); so is every pose on the screw motion through it.
//
// The flank half-angle alpha is the angle between a flank and the radial direction in an
// axial section (ISO: 30 deg); for this sharp triangular profile tan(alpha) = p / (2 (c1-c2)).
#pragma once

#include <cmath>
#include <string>

namespace screwsim::thread {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;

struct ThreadGeometry {
  double pitch = 1.30e-3;         // p (m), > 0
  double major_radius = 5.0e-3;   // c1, crest radius (m)
  double minor_radius = 3.8e-3;   // c2, root radius (m), 0 < c2 < c1
  double length = 20.0e-3;        // threaded length along the axis (m), > 0 (hole: its depth)

  double lead_per_radian() const { return pitch / kTwoPi; }                 // kappa (m/rad)
  double flank_slope() const { return 2.0 * (major_radius - minor_radius) / pitch; }  // s
  double flank_angle() const {                                              // alpha (rad)
    return std::atan(0.5 * pitch / (major_radius - minor_radius));
  }
};

// Most turns (length / pitch) a thread may have: bounds the section buffers (and keeps their
// int sizes from overflowing; a 1 m rod of pitch 0.5 mm has 2000 turns).
inline constexpr double kMaxTurns = 1.0e5;

// Throws std::invalid_argument naming `name.field` and the allowed range when a field is not
// finite or out of range (pitch > 0, 0 < minor_radius < major_radius, length > 0,
// length / pitch <= kMaxTurns).
void ValidateThreadGeometry(const ThreadGeometry& g, const std::string& name);

// The hole for a screw: radii scaled by `scale` (> 1), same pitch, the given depth (m).
ThreadGeometry TappedHole(const ThreadGeometry& screw, double scale, double depth);

}  // namespace screwsim::thread
