#!/usr/bin/env bash
# Several builds of the thread model timed side by side in one process: the wrench of
# bench_thread.py section 1 at 2, 8, 32 and 128 threads, every build's batch in turn, round
# after round (benchmarks/cpp/wrench_ab.cpp); prints, never asserts.
#
#   bash benchmarks/bench_wrench_ab.sh                 # HEAD against the working tree
#   bash benchmarks/bench_wrench_ab.sh 8a4a5bc HEAD .  # git revisions; "." is the working tree
#   ROUNDS=300 SECTIONS=10 REFINE=8 bash benchmarks/bench_wrench_ab.sh ...   # the defaults
#   SCREWSIM_THREAD_KERNEL=avx2-fma bash benchmarks/bench_wrench_ab.sh ...   # that kernel
#
# Each build is one revision's cpp/ (git archive) with benchmarks/cpp/wrench_ab_lib.cpp of the
# working tree, compiled as the package's CMake build compiles the core (-O3 -DNDEBUG -fPIC)
# into a shared library; the libraries are loaded side by side (RTLD_LOCAL). On a machine whose
# speed drifts (a shared VM), only ratios measured this way, within one run, are worth quoting.
# Needs git, g++ and Eigen (see bench_wrench_cpp.sh).
set -euo pipefail
ROUNDS=${ROUNDS:-300}
SECTIONS=${SECTIONS:-10}
REFINE=${REFINE:-8}
for arg in ROUNDS SECTIONS REFINE; do
  if ! [[ ${!arg} =~ ^[0-9]+$ ]] || [ "${!arg}" -lt 1 ]; then
    echo "bench_wrench_ab.sh: $arg must be an integer >= 1, got '${!arg}'" >&2
    exit 2
  fi
done
ROOT=$(cd "$(dirname "$0")/.." && pwd)
REVS=("$@")
[ ${#REVS[@]} -gt 0 ] || REVS=(HEAD .)
PY=${PYTHON:-python}
SCRIPT=bench_wrench_ab.sh
# shellcheck source=_cpp_env.sh
source "$ROOT/benchmarks/_cpp_env.sh"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
LIBS=()
k=0
for rev in "${REVS[@]}"; do
  k=$((k + 1))
  if [ "$rev" = . ]; then
    src=$ROOT
    name=work
  else
    if ! git -C "$ROOT" rev-parse --verify --quiet "$rev^{commit}" >/dev/null; then
      echo "bench_wrench_ab.sh: '$rev' is not a git revision (or '.' for the working tree)" >&2
      exit 2
    fi
    src=$TMP/src$k
    mkdir -p "$src"
    git -C "$ROOT" archive "$rev" cpp | tar -x -C "$src"
    name=$(git -C "$ROOT" rev-parse --short "$rev")
  fi
  lib=$TMP/$k-$name.so
  g++ -O3 -DNDEBUG -std=gnu++17 -fPIC -shared -DEIGEN_MPL2_ONLY -I "$src/cpp/include" \
    -I "$EIGEN" -I "$MUJOCO_INC" "$ROOT/benchmarks/cpp/wrench_ab_lib.cpp" \
    "$src"/cpp/src/thread/*.cpp -o "$lib"
  LIBS+=("$lib")
done
g++ -O2 -std=gnu++17 "$ROOT/benchmarks/cpp/wrench_ab.cpp" -o "$TMP/wrench_ab" -ldl
echo "thread wrench, $SECTIONS sections x refine $REFINE, bench_thread.py section 1's screws" \
  "(kernel: SCREWSIM_THREAD_KERNEL=${SCREWSIM_THREAD_KERNEL:-unset, so baseline}):"
"$TMP/wrench_ab" "$ROUNDS" "$SECTIONS" "$REFINE" "${LIBS[@]}"
