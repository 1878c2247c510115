// The screw of the C++ thread benchmarks (wrench_harness.cpp, wrench_ab_lib.cpp), as
// bench_thread.py section 1 makes it: a paper-like thread (pitch 1.3 mm, radii 5.0 / 3.8 mm,
// the hole's radii x 1.07 as ThreadModel's default hole) `turns` long in a hole as deep.
#pragma once

#include <cmath>

#include "screwsim/thread/model.hpp"

namespace screwsim::bench {

inline void BenchThreads(double turns, thread::ThreadGeometry* screw,
                         thread::ThreadGeometry* hole) {
  screw->pitch = 1.3e-3;
  screw->major_radius = 5e-3;
  screw->minor_radius = 3.8e-3;
  screw->length = turns * screw->pitch;
  *hole = *screw;
  hole->major_radius *= 1.07;
  hole->minor_radius *= 1.07;
}

// How far section 1 pushes the screw past the middle of its free play: out of the free play
// by 30 um (bench_thread.loaded()).
inline double BenchPush(const thread::ThreadModel& m) { return m.axial_free_play() + 30e-6; }

// Section 1's pose and twist: ThreadModel.centred_pose(turns, axial_offset=free play + 30 um),
// R = Rz(2 pi turns) Rx(pi) as it computes it (the push into the hole, so the tip is past the
// hole's bottom), turning on its screw motion at 1 rad/s (bench_thread.turning()).
inline void BenchPose(const thread::ThreadModel& m, double turns, Isometry3* X, Vector6* V) {
  const double a = 2.0 * thread::kPi * turns, c = std::cos(a), s = std::sin(a);
  *X = Isometry3::Identity();
  X->linear() << c, s, 0, s, -c, 0, 0, 0, -1;
  // (the push summed first, as centred_pose gets it)
  X->translation() << 0, 0, turns * m.screw().pitch + BenchPush(m);
  *V << 0, 0, m.screw().lead_per_radian(), 0, 0, 1.0;
}

}  // namespace screwsim::bench
