"""The wrench's CPU kernels (screwsim.thread_kernels): each one equals the NumPy reference,
they agree with each other to rounding, and the choice is validated (function and
environment variable)."""

import os
import subprocess
import sys

import numpy as np
import pytest
import screwsim
from screwsim import ThreadGeometry, ThreadModel
from screwsim.reference import thread_numpy as ref
from thread_poses import random_pose, random_twist

PAPER = ThreadGeometry.paper()
KERNELS = screwsim.thread_kernels()


def _poses(model, n, seed):
    rng = np.random.default_rng(seed)
    return (
        np.array([random_pose(model, rng, max_offset=3e-4, max_tilt=0.02, turns=(1, 15))
                  for _ in range(n)]),
        np.array([random_twist(rng) for _ in range(n)]),
    )


def test_the_baseline_kernel_is_always_there_and_the_default():
    assert KERNELS[0] == "baseline"
    assert set(KERNELS) <= {"baseline", "avx2-fma"}
    if "SCREWSIM_THREAD_KERNEL" not in os.environ:
        assert screwsim.thread_kernel() == "baseline"


@pytest.mark.parametrize("thread_kernel", KERNELS, indirect=True)
@pytest.mark.parametrize("refine", [1, None])
def test_every_kernel_equals_the_numpy_reference(thread_kernel, refine):
    assert screwsim.thread_kernel() == thread_kernel
    kw = {} if refine is None else {"refine": refine}
    model = ThreadModel(PAPER, friction=0.2, damping=30.0, **kw)
    X, V = _poses(model, 25, seed=77)
    compared = 0
    for x, v in zip(X, V):
        w = model.wrench(x, v)
        w_ref, _ = ref.wrench(
            model.screw, model.hole, x, v, stiffness=model.stiffness, friction=model.friction,
            slip_velocity=model.slip_velocity, sections=model.sections, damping=model.damping,
            refine=model.refine,
        )
        f_scale = max(np.linalg.norm(w_ref[:3]), 1e-30)
        t_scale = max(np.linalg.norm(w_ref[3:]), 1e-30)
        assert np.abs(w[:3] - w_ref[:3]).max() <= 1e-9 * f_scale
        assert np.abs(w[3:] - w_ref[3:]).max() <= 1e-9 * t_scale
        compared += f_scale > 1e-3
    assert compared > 10


@pytest.mark.skipif(len(KERNELS) < 2, reason="this CPU runs only the baseline kernel")
def test_the_kernels_agree_to_rounding():
    """FMA contraction is the only difference: far below the 1e-9 of the reference tests."""
    before = screwsim.thread_kernel()
    model = ThreadModel(PAPER, friction=0.2)
    X, V = _poses(model, 200, seed=78)
    out = {}
    try:
        for k in KERNELS:
            screwsim.set_thread_kernel(k)
            out[k] = model.wrench_batch(X, V)
    finally:
        screwsim.set_thread_kernel(before)
    a, b = out["baseline"], out["avx2-fma"]
    scale = np.maximum(np.abs(a).max(axis=1, keepdims=True), 1e-30)
    assert (np.abs(a - b) / scale).max() <= 1e-11
    assert np.abs(a).max() > 1.0  # in contact


def test_set_thread_kernel_rejects_an_unknown_name_or_type():
    before = screwsim.thread_kernel()
    with pytest.raises(ValueError, match="kernel must be 'auto', 'baseline' or 'avx2-fma'"):
        screwsim.set_thread_kernel("avx512")
    with pytest.raises(TypeError, match="name must be a str"):
        screwsim.set_thread_kernel(1)
    assert screwsim.thread_kernel() == before
    if "avx2-fma" not in KERNELS:
        with pytest.raises(ValueError, match="needs a CPU with AVX2 and FMA"):
            screwsim.set_thread_kernel("avx2-fma")
    screwsim.set_thread_kernel("auto")
    assert screwsim.thread_kernel() == KERNELS[-1]
    screwsim.set_thread_kernel(before)


def _run_with_env(value):
    env = dict(os.environ, SCREWSIM_THREAD_KERNEL=value)
    return subprocess.run(
        [sys.executable, "-c", "import screwsim; print(screwsim.thread_kernel())"],
        env=env, capture_output=True, text=True, timeout=120,
    )


def test_the_environment_variable_picks_the_kernel_and_a_misspelt_one_fails_at_import():
    for value, expected in (("baseline", "baseline"), ("auto", KERNELS[-1])):
        r = _run_with_env(value)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == expected
    r = _run_with_env("fast")
    assert r.returncode != 0
    assert "SCREWSIM_THREAD_KERNEL" in r.stderr and "'fast'" in r.stderr
