# Sourced by the C++ benchmark scripts (bench_wrench_cpp.sh, bench_wrench_ab.sh): sets EIGEN and
# MUJOCO_INC, the include folders their g++ lines need, or exits 2 with what to install.
# Reads SCRIPT (the caller's name, for messages) and PY (the Python whose packages to look in).
EIGEN=$("$PY" - <<'PYEOF'
import os, sys
for p in sys.path:
    d = os.path.join(p, "cmeel.prefix", "include", "eigen3")
    if os.path.isdir(d):
        print(d)
        break
else:
    print("/usr/include/eigen3")
PYEOF
)
if [ ! -f "$EIGEN/Eigen/Core" ]; then
  echo "$SCRIPT: Eigen not found (looked in $EIGEN); it is only a build" \
    "requirement of the package: pip install cmeel-eigen==3.4.1 (as pyproject.toml)" \
    "or apt-get install libeigen3-dev" >&2
  exit 2
fi
if ! MUJOCO_INC=$("$PY" -c "import mujoco, os; print(os.path.dirname(mujoco.HEADERS_DIR))"); then
  echo "$SCRIPT: cannot import mujoco with $PY (set PYTHON to the package's interpreter)" >&2
  exit 2
fi
