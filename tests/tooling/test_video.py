"""Recorded states and videos: the states are the simulation's, the video has one frame per
state, is not blank and carries the phase overlay."""

from __future__ import annotations

import subprocess

import imageio_ffmpeg
import numpy as np
import pytest
import screwsim
from screwsim.trial import TrialStates
from screwsim.video import render_frames, write_video


def decode(path, width, height) -> np.ndarray:
    """The frames of a video as (n, height, width, 3) uint8, decoded by ffmpeg."""
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path),
                          "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


@pytest.fixture(scope="module")
def recorded():
    return screwsim.run_trial(seed=5, task="hold", duration=0.2, record_states=25)


def test_recording_states_leaves_the_signals_and_the_row_unchanged(recorded):
    plain = screwsim.run_trial(seed=5, task="hold", duration=0.2)
    for k, a in plain.signals.items():
        np.testing.assert_array_equal(a, recorded.signals[k])
    a, b = plain.row(), recorded.row()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b and plain.states is None


def test_states_are_every_n_ticks_plus_the_final_state(recorded):
    s = recorded.states
    assert isinstance(s, TrialStates) and s.phase == ("hold",) * len(s)
    # 200 ticks recorded every 25 -> ticks 0, 25, ..., 175, then the end state at 200
    np.testing.assert_allclose(s.time, [*np.arange(0, 0.2, 0.025), 0.2], atol=1e-9)
    scene = screwsim.build_scene(s.scene)
    assert s.qpos.shape == (9, scene.model.nq)


def test_recorded_qpos_is_the_simulation_state():
    """The reconstructed qpos (arm joints from the log, screw from its ground-truth pose) equals
    MuJoCo's own qpos at the end of the phase."""
    from screwsim import _core
    from screwsim.kinematics import solve_ik, tool_down
    from screwsim.sim import Simulation
    from screwsim.trial import states_from_phases

    scene = screwsim.build_scene()
    sim = Simulation(scene)
    p = np.array(scene.config.head_position) + [0, 0, 0.02]
    R = tool_down(tilt=scene.config.tilt)
    sim.reset(solve_ik(scene.model, p, R))
    res = sim.run(_core.PoseHoldController(p_ref=p, R_ref=R), duration=0.1, log_every=5)
    states = states_from_phases(scene, [("hold", res)], every=10, logged_every=5)
    np.testing.assert_allclose(states.qpos[-1], scene.data.qpos, atol=1e-12)
    assert states.time[-1] == pytest.approx(scene.data.time)


def test_frames_are_not_blank_and_carry_the_overlay(recorded):
    frames = list(render_frames(recorded.states, width=320, height=240))
    bare = next(render_frames(recorded.states, width=320, height=240, overlay=False))
    assert len(frames) == len(recorded.states)
    assert frames[0].shape == (240, 320, 3) and frames[0].dtype == np.uint8
    assert all(f.std() > 10.0 for f in frames)  # a blank or black frame has ~0
    corner = (slice(0, 15), slice(0, 60))
    assert np.abs(frames[0][corner].astype(int) - bare[corner].astype(int)).max() > 100
    far = (slice(120, 240), slice(160, 320))
    np.testing.assert_array_equal(frames[0][far], bare[far])


def test_the_video_has_one_frame_per_state_and_is_not_blank(recorded, tmp_path):
    path = tmp_path / "hold.mp4"
    info = write_video(recorded.states, path, width=320, height=240)
    assert info.frames == len(recorded.states) == 9
    assert info.fps == pytest.approx(40.0)  # one state per 25 ms, played in real time
    frames_read, _secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames_read == 9
    pixels = decode(path, 320, 240)
    assert len(pixels) == 9 and min(p.std() for p in pixels) > 10.0


def test_bad_video_arguments():
    with pytest.raises(TypeError, match="states must be TrialStates"):
        next(render_frames(None))
    states = screwsim.run_trial(seed=0, duration=0.01, record_states=5).states
    with pytest.raises(ValueError, match=r"camera must be one of \['closeup', 'overview'\]"):
        next(render_frames(states, camera="top"))
    with pytest.raises(ValueError, match=r"width must be an integer in \[16, 1280\]"):
        next(render_frames(states, width=4000))
