#!/usr/bin/env bash
# The thread wrench timed in C++ alone (benchmarks/cpp/wrench_harness.cpp), for comparing builds
# of the thread model (docs/THREAD_MODEL.md "Performance"); prints, never asserts.
#
#   bash benchmarks/bench_wrench_cpp.sh [SECTIONS [REFINE [ROUNDS]]]   # default 10 8 5
#   CALLGRIND=1 bash benchmarks/bench_wrench_cpp.sh 10 8               # instructions per wrench
#   POSE=bench bash benchmarks/bench_wrench_cpp.sh                     # bench_thread.py section 1's pose
#   SCREWSIM_THREAD_KERNEL=auto bash benchmarks/bench_wrench_cpp.sh  # avx2-fma where the CPU has it (unset: baseline)
#
# Per thread count: the best time per wrench over ROUNDS runs of the harness (each the best of
# 400 batches), and the spread of the cost per thread over 2 / 8 / 32 / 128 threads as
# bench_thread.py prints it. Needs g++, Eigen (the cmeel-eigen wheel the build uses, which
# `pip install .` does not leave installed: `pip install cmeel-eigen==3.4.1`, or
# /usr/include/eigen3) and the mujoco wheel's headers; CALLGRIND=1 needs valgrind.
set -euo pipefail
SECTIONS=${1:-10}
REFINE=${2:-8}
ROUNDS=${3:-5}
for arg in SECTIONS REFINE ROUNDS; do
  if ! [[ ${!arg} =~ ^[0-9]+$ ]] || [ "${!arg}" -lt 1 ]; then
    echo "bench_wrench_cpp.sh: $arg must be an integer >= 1, got '${!arg}'" >&2
    exit 2
  fi
done
POSE=${POSE:-tip}
if [ "$POSE" != tip ] && [ "$POSE" != bench ]; then
  echo "bench_wrench_cpp.sh: POSE must be tip or bench, got '$POSE'" >&2
  exit 2
fi
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PY=${PYTHON:-python}
SCRIPT=bench_wrench_cpp.sh
# shellcheck source=_cpp_env.sh
source "$ROOT/benchmarks/_cpp_env.sh"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
BIN=$TMP/wrench_harness
g++ -O3 -std=gnu++17 -DEIGEN_MPL2_ONLY -I "$ROOT/cpp/include" -I "$EIGEN" -I "$MUJOCO_INC" \
  "$ROOT/benchmarks/cpp/wrench_harness.cpp" "$ROOT"/cpp/src/thread/*.cpp -o "$BIN"
"$BIN" 1 1 "$SECTIONS" "$REFINE" >/dev/null  # the model's own checks (sections, refine)
echo "thread wrench in C++, $SECTIONS sections x refine $REFINE (best of $ROUNDS runs;" \
  "kernel: SCREWSIM_THREAD_KERNEL=${SCREWSIM_THREAD_KERNEL:-unset, so baseline}):"
if [ "${CALLGRIND:-0}" = 1 ]; then
  refs() {  # instructions of one harness run: THREADS CALLS
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$BIN" "$1" "$2" "$SECTIONS" \
      "$REFINE" "$POSE" 2>&1 | awk '/refs:/ {gsub(",", "", $4); print $4}'
  }
  for n in 1 2 16 128; do
    # 400 batches x 5 calls; includes the process start-up (~1 M instructions)
    echo "$n threads: $(($(refs "$n" 5) / 2000)) instructions per wrench"
  done
  # exact: the difference of runs with 2 and 1 calls per batch (400 more wrenches, no start-up)
  for n in 2 8 32 128; do
    echo "$n $(( ($(refs "$n" 2) - $(refs "$n" 1)) / 400 ))"
  done | awk '{pt = $2 / $1; printf "%4d threads: %d instructions per wrench (exact), %.0f per thread\n", $1, $2, pt
    s += pt; c++; if (pt > mx) mx = pt; if (mn == 0 || pt < mn) mn = pt
    x = 1 / $1; sx += x; sxx += x * x; sy += pt; sxy += x * pt }
    END { F = (c * sxy - sx * sy) / (c * sxx - sx * sx); b = (sy - F * sx) / c
      printf "instructions per thread over 2..128: spread +-%.1f %%, F = %.0f, b = %.0f, F / b = %.2f\n",
        (mx - mn) / 2 / (s / c) * 100, F, b, F / b }'
  exit 0
fi
for n in 1 2 8 16 32 128; do
  best=1e9
  for _ in $(seq "$ROUNDS"); do
    t=$("$BIN" "$n" $((400 / n + 5)) "$SECTIONS" "$REFINE" "$POSE" | awk '{print $3}')
    best=$(echo "$t $best" | awk '{print ($1 < $2) ? $1 : $2}')
  done
  echo "$n $best"
done | awk '{pt = $2 / $1 * 1000; printf "%4d threads %8.3f us %7.1f ns/thread\n", $1, $2, pt
  if ($1 == 2 || $1 == 8 || $1 == 32 || $1 == 128) { s += pt; c++; if (pt > mx) mx = pt
    if (mn == 0 || pt < mn) mn = pt
    x = 1 / $1; sx += x; sxx += x * x; sy += pt; sxy += x * pt } }  # t/n = b + F/n
  END { m = s / c; printf "cost per thread over 2..128: mean %.0f ns, spread +-%.0f %%\n", m,
    (mx - mn) / 2 / m * 100
    F = (c * sxy - sx * sy) / (c * sxx - sx * sx); b = (sy - F * sx) / c
    printf "fit t(n) = F + b n over 2..128: F = %.0f ns per wrench, b = %.0f ns per thread," \
      " F / b = %.2f (+-25 %% needs <= 1.22)\n", F, b, F / b }'
