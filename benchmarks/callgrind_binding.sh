#!/bin/bash
# The wrench_batch binding's own work per wrench (everything in the call but CalcThreadWrench:
# the shape, finite and rigid-transform checks, the copies in and out, ThreadData), counted by
# valgrind's callgrind on bench_thread.py section 1's 2-thread screw, 2 batches of 400.
# One model.wrench call first does the numpy C API's one-time set-up (pybind11's call_once),
# so that it is not counted in the batches.
# Needs valgrind; ~1 min.
#
#   bash benchmarks/callgrind_binding.sh [PYTHON]
set -euo pipefail
PY=${1:-python}
cd "$(dirname "$0")"
command -v valgrind >/dev/null || { echo "valgrind not found (apt-get install valgrind)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
PYTHONPATH=. valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" "$PY" -c "
import bench_thread as b
from screwsim import ThreadGeometry, ThreadModel
geo = ThreadGeometry(pitch=1.30e-3, major_radius=5.0e-3, minor_radius=3.8e-3, length=2 * 1.30e-3)
m = ThreadModel(geo)
X, V = b.loaded(m, 2), b.turning(geo)
m.wrench(X, V)
f = b.wrench_batch_fn(m, X, V, 400)
f()
f()
" >/dev/null 2>&1
tree=$(callgrind_annotate --threshold=100 --tree=calling --inclusive=yes --show-percs=no "$tmp/cg" 2>/dev/null)
count() { awk '{gsub(",", "", $1); print $1}'; }
# the binding: the function that calls CalcThreadWrench
binding=$(grep -B1 ">   .*CalcThreadWrench" <<<"$tree" | head -1 | count)
inside=$(grep -E "^ *[0-9,]+  \*  .*CalcThreadWrench" <<<"$tree" | head -1 | count)
# (model.wrench's own CalcThreadWrench call is one of 801)
echo "per wrench: CalcThreadWrench $((inside / 801)), the binding's own work $(( (binding - inside * 800 / 801) / 800 )) instructions"
