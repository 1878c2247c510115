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


def _quarter_turn_tilt(model):
    """The screw lying along h_y: section 0's plane is normal to its axis, so the frames take
    their scalar fall-back (FillSectionFrame's) there. (Outside the model's domain: no pose in
    it takes the fall-back.)"""
    X = model.centred_pose(3.0)
    R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    X[:3, :3] = R @ X[:3, :3]
    return X


@pytest.mark.skipif(screwsim._core._thread_frame_lanes() != 4,
                    reason="this CPU has no AVX: the baseline's frames run two lanes only")
def test_the_baseline_frames_give_the_same_bits_two_or_four_sections_at_a_time():
    """The baseline kernel works out its base sections' frames, and the screw profiles' end
    vertices and grid ranges, four sections at a time with AVX and two without: the wrench must
    be the same to the last bit, so the baseline's results do not depend on the CPU. Section
    counts on and off a multiple of four and past one chunk (16), refinement on and off, and
    a pose that takes the frames' scalar fall-back."""
    core = screwsim._core
    before, lanes_before = screwsim.thread_kernel(), core._thread_frame_lanes()
    screwsim.set_thread_kernel("baseline")
    try:
        for sections in (1, 3, 10, 16, 17, 33, 70):
            for refine in (1, 8):
                model = ThreadModel(PAPER, friction=0.2, damping=30.0, sections=sections,
                                    refine=refine)
                X, V = _poses(model, 30, seed=79 + sections)
                out = {}
                for lanes in (2, 4):
                    core._set_thread_frame_lanes(lanes)
                    assert core._thread_frame_lanes() == lanes
                    out[lanes] = model.wrench_batch(X, V)
                    # the quarter-turn tilt is outside the model's domain (its wrench is refused),
                    # so the kernels' test hook takes it there
                    out[lanes, "fall-back"] = model._impl._wrench_batch_native(
                        _quarter_turn_tilt(model)[None], V[:1], domain=False)
                assert np.array_equal(out[2], out[4]), (sections, refine)
                assert np.array_equal(out[2, "fall-back"], out[4, "fall-back"]), sections
                assert np.isfinite(out[4]).all() and np.isfinite(out[4, "fall-back"]).all()
                assert np.abs(out[4]).max() > 1.0  # in contact
    finally:
        core._set_thread_frame_lanes(lanes_before)
        screwsim.set_thread_kernel(before)


def test_the_frame_lanes_hook_rejects_anything_but_two_or_four():
    core = screwsim._core
    before = core._thread_frame_lanes()
    for bad in (0, 1, 3, 8):
        with pytest.raises(ValueError, match="lanes must be 2 or 4"):
            core._set_thread_frame_lanes(bad)
    assert core._thread_frame_lanes() == before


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
