"""No heap allocation in the 1 kHz loop: malloc is counted (LD_PRELOAD shim) around the adapter
read + hybrid law repeated 1 000 and 101 000 times; the counts must not grow with n."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import pytest

SHIM = r"""
#include <stddef.h>
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
static long count = 0;
static int on = 0;
void *malloc(size_t n) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_malloc(n); }
void *calloc(size_t a, size_t b) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_calloc(a, b); }
void *realloc(void *p, size_t n) { if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED); return __libc_realloc(p, n); }
int posix_memalign(void **p, size_t a, size_t n) {
  if (on) __atomic_add_fetch(&count, 1, __ATOMIC_RELAXED);
  *p = __libc_memalign(a, n); return *p ? 0 : 12;
}
long screwsim_alloc_count(void) { return count; }
void screwsim_alloc_enable(int e) { on = e; }
"""

CHILD = textwrap.dedent("""
    import ctypes, math, sys
    import screwsim
    from screwsim import _core, control as C
    sys.path.insert(0, sys.argv[1])
    from control_arm import PLATE_FRAME, tilted_above_plate
    lib = ctypes.CDLL(None)
    lib.screwsim_alloc_count.restype = ctypes.c_long
    scene, _ = tilted_above_plate(0.005)
    ph = C.Phase(frame=PLATE_FRAME, modes=("admittance", "admittance", "force", "impedance",
                                           "admittance", "position"), force=(0, 0, 1, 0, 0, 0),
                 screw_pitch=1.3e-3, motion=C.Motion.rotation(axis=(0, 0, 1), angle=1.0, speed=0.5))
    counts = []
    for n in (1000, 101000):
        ctl = ph.controller()
        lib.screwsim_alloc_enable(1)
        c0 = lib.screwsim_alloc_count()
        _core.bench_control_tick(model=scene.model, data=scene.data, controller=ctl, n=n)
        counts.append(lib.screwsim_alloc_count() - c0)
        lib.screwsim_alloc_enable(0)
    print(counts[0], counts[1])
""")


@pytest.mark.skipif(shutil.which("gcc") is None or not sys.platform.startswith("linux"),
                    reason="needs gcc and glibc")
def test_control_tick_does_not_allocate(tmp_path):
    src = tmp_path / "shim.c"
    src.write_text(SHIM)
    lib = tmp_path / "libshim.so"
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    env = dict(os.environ, LD_PRELOAD=str(lib))
    out = subprocess.run([sys.executable, "-c", CHILD, os.path.dirname(__file__)], env=env,
                         capture_output=True, text=True, check=True, timeout=120)
    few, many = map(int, out.stdout.split()[-2:])
    # 4 x 100 000 more calls of read/compute/mj_step: any per-tick allocation would add >= 1e5
    assert many - few < 100, (few, many)
