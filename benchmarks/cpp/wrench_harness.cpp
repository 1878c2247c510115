// The thread wrench timed in C++ alone, no Python: the measurements of docs/THREAD_MODEL.md
// "Performance" that compare builds (benchmarks/bench_wrench_cpp.sh builds and runs it).
//
//   wrench_harness THREADS CALLS SECTIONS REFINE [POSE]
//
// A paper-like thread (pitch 1.3 mm, radii 5.0 / 3.8 mm, hole radii x 1.07) THREADS turns long,
// concentric, pushed 30 um past the free play and turning on its screw motion; prints the best
// time per wrench over 400 batches of CALLS wrenches. POSE "tip" (default): the tip THREADS
// pitches deep less the push, screwing in; "bench": benchmarks/bench_thread.py section 1's pose
// (ThreadModel.centred_pose with the push into the hole, so the tip is past the hole's bottom,
// and turning(): the other way round).
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <string>

#include "bench_screw.hpp"
#include "screwsim/thread/model.hpp"

using namespace screwsim;
using namespace screwsim::thread;

int main(int argc, char** argv) {
  const std::string pose = argc == 6 ? argv[5] : "tip";
  if ((argc != 5 && argc != 6) || (pose != "tip" && pose != "bench")) {
    std::fprintf(stderr, "usage: %s THREADS CALLS SECTIONS REFINE [tip|bench]\n", argv[0]);
    return 2;
  }
  const double n = std::atof(argv[1]);
  const int calls = std::atoi(argv[2]);
  if (!(n > 0.0) || calls < 1) {
    std::fprintf(stderr, "THREADS must be > 0 and CALLS >= 1\n");
    return 2;
  }
  ThreadGeometry g, h;
  bench::BenchThreads(n, &g, &h);
  ThreadSettings st;
  st.sections = std::atoi(argv[3]);
  st.refine = std::atoi(argv[4]);
  try {
    const ThreadModel m(g, h, st);
    ThreadData d(m);
    ThreadWrench w;
    Isometry3 X = Isometry3::Identity();
    Vector6 V;
    const double push = bench::BenchPush(m);
    if (pose == "tip") {  // s_z = -h_z, the tip n p - push deep
      X.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      X.translation() << 0, 0, n * g.pitch - push;
      V << 0, 0, -g.lead_per_radian(), 0, 0, -1.0;
    } else {
      bench::BenchPose(m, n, &X, &V);
    }
    double best = 1e9, check = 0.0;
    for (int r = 0; r < 400; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < calls; ++i) {
        CalcThreadWrench(m, X, V, &d, &w);
        check += w.F_s_h[2];  // keeps the calls
      }
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (t / calls < best) best = t / calls;
    }
    std::printf("%6.1f threads %8.3f us  %7.1f ns/thread  pieces %d  (check %.3g)\n", n,
                best * 1e6, best / n * 1e9, w.pieces, check);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
