// Times the thread wrench of several builds of the thread model in one process
// (benchmarks/bench_wrench_ab.sh builds them):
//
//   wrench_ab ROUNDS SECTIONS REFINE LIB...
//
// Each LIB is wrench_ab_lib.cpp with one revision's cpp/src/thread, as a shared library. Every
// round times one batch of each LIB at 2, 8, 32 and 128 threads in turn, so a slow spell of the
// machine lands on all builds alike; the best of ROUNDS per build and thread count is kept, and
// printed with the fit t(n) = F + b n and the spread of t(n) / n as bench_thread.py prints them.
#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

typedef int (*Setup)(int, int, const char**);
typedef double (*Run)(int, double*);

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s ROUNDS SECTIONS REFINE LIB...\n", argv[0]);
    return 2;
  }
  const int rounds = std::atoi(argv[1]), sections = std::atoi(argv[2]),
            refine = std::atoi(argv[3]);
  if (rounds < 1) {
    std::fprintf(stderr, "ROUNDS must be >= 1, got %s\n", argv[1]);
    return 2;
  }
  const int L = argc - 4;
  std::vector<Run> runs;
  for (int l = 0; l < L; ++l) {
    // RTLD_LOCAL: each library keeps its own copy of the model's symbols
    void* h = dlopen(argv[4 + l], RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) {
      std::fprintf(stderr, "%s\n", dlerror());
      return 1;
    }
    const char* error = nullptr;
    if (reinterpret_cast<Setup>(dlsym(h, "screwsim_ab_setup"))(sections, refine, &error) != 0) {
      std::fprintf(stderr, "%s: %s\n", argv[4 + l], error);
      return 2;
    }
    runs.push_back(reinterpret_cast<Run>(dlsym(h, "screwsim_ab_run")));
  }
  const double threads[4] = {2, 8, 32, 128};
  std::vector<double> best(4 * L, INFINITY), fz(4 * L);
  for (int r = 0; r < rounds; ++r) {
    for (int l = 0; l < L; ++l) {
      for (int i = 0; i < 4; ++i) {
        const double t = runs[l](i, &fz[4 * l + i]);
        best[4 * l + i] = std::fmin(best[4 * l + i], t);
      }
    }
  }
  std::printf("%-12s %9s %9s %9s %9s  %7s %7s %6s %8s  %s\n", "build", "2", "8", "32", "128",
              "F us", "b us", "F/b", "spread", "fz at 2 threads (N)");
  for (int l = 0; l < L; ++l) {
    // least squares of t(n) / n = b + F / n, each thread count weighing the same
    double s11 = 0, s12 = 0, s22 = 0, y1 = 0, y2 = 0, lo = INFINITY, hi = 0, mean = 0;
    for (int i = 0; i < 4; ++i) {
      const double p = best[4 * l + i] * 1e6 / threads[i], a = 1.0 / threads[i];
      s11 += a * a;
      s12 += a;
      s22 += 1.0;
      y1 += a * p;
      y2 += p;
      lo = std::fmin(lo, p);
      hi = std::fmax(hi, p);
      mean += p / 4;
    }
    const double det = s11 * s22 - s12 * s12;
    const double F = (y1 * s22 - s12 * y2) / det, b = (s11 * y2 - s12 * y1) / det;
    std::string name = argv[4 + l];
    name = name.substr(name.find_last_of('/') + 1);
    if (name.size() > 3 && name.compare(name.size() - 3, 3, ".so") == 0) {
      name.resize(name.size() - 3);
    }
    std::printf("%-12s", name.c_str());
    for (int i = 0; i < 4; ++i) std::printf(" %9.3f", best[4 * l + i] * 1e6);
    std::printf("  %7.3f %7.3f %6.2f %7.1f%%  %.12g\n", F, b, F / b, (hi - lo) / 2 / mean * 100,
                fz[4 * l]);
  }
  std::printf("(us per wrench, best of %d interleaved rounds; +-25 %% needs F / b <= 1.22)\n",
              rounds);
}
