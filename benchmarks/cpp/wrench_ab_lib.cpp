// One build of the thread model as a shared library, for benchmarks/bench_wrench_ab.sh: the
// wrench of bench_thread.py section 1 (a concentric screw 2, 8, 32 or 128 turns long in a hole
// as deep, pushed 30 um past the free play into the hole and turning on its screw motion), so
// that wrench_ab.cpp can time several builds in one process, batch by batch in turn.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "bench_screw.hpp"
#include "screwsim/thread/model.hpp"

using namespace screwsim;
using namespace screwsim::thread;

namespace {

struct Case {
  std::unique_ptr<ThreadModel> model;
  std::unique_ptr<ThreadData> data;
  Isometry3 X = Isometry3::Identity();
  Vector6 V = Vector6::Zero();
  int calls = 0;
};

constexpr int kThreads[4] = {2, 8, 32, 128};
Case g_cases[4];

}  // namespace

// The four screws at SECTIONS x REFINE; 0, or 1 with the model's message in *error.
extern "C" __attribute__((visibility("default"))) int screwsim_ab_setup(int sections, int refine,
                                                                        const char** error) {
  static std::string message;
  try {
    for (int i = 0; i < 4; ++i) {
      ThreadGeometry g, h;
      bench::BenchThreads(kThreads[i], &g, &h);
      ThreadSettings st;
      st.sections = sections;
      st.refine = refine;
      Case& c = g_cases[i];
      c.model.reset(new ThreadModel(g, h, st));
      c.data.reset(new ThreadData(*c.model));
      bench::BenchPose(*c.model, kThreads[i], &c.X, &c.V);
      c.calls = std::max(20, 2000 / kThreads[i]);  // as section 1's batches
    }
  } catch (const std::exception& e) {
    message = e.what();
    *error = message.c_str();
    return 1;
  }
  return 0;
}

// One batch of screw i's wrench: seconds per wrench; *fz: its axial force (N), for checking
// that the builds compute the same wrench.
extern "C" __attribute__((visibility("default"))) double screwsim_ab_run(int i, double* fz) {
  Case& c = g_cases[i];
  ThreadWrench w;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < c.calls; ++k) CalcThreadWrench(*c.model, c.X, c.V, c.data.get(), &w);
  const auto t1 = std::chrono::steady_clock::now();
  *fz = w.F_s_h[2];
  return std::chrono::duration<double>(t1 - t0).count() / c.calls;
}
