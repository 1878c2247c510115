"""The iiwa 14's joint speed limits (KUKA's data sheet: 85, 85, 100, 75, 130, 135, 135 deg/s):
a monitor in the 1 kHz loop, and a labelled trial failure when a skill drives past them."""

from __future__ import annotations

import math

import numpy as np
import pytest
import screwsim
from screwsim import _core
from screwsim.kinematics import JOINT_VELOCITY_LIMITS
from screwsim.sim import Simulation


def test_the_limits_are_the_data_sheets():
    np.testing.assert_allclose(np.degrees(JOINT_VELOCITY_LIMITS),
                               [85, 85, 100, 75, 130, 135, 135])


def test_the_monitor_ends_a_phase_when_a_joint_outruns_its_limit(above_head_posture):
    """A stiff PD step of 1 rad on joint 7 turns it at several rad/s: the monitor ends the
    phase on the tick the measured |qd7| first exceeds 135 deg/s, and not before."""
    sim = Simulation(screwsim.build_scene())
    sim.reset(above_head_posture)
    q = np.array(above_head_posture, float)
    q[6] += 1.0
    ctl = _core.JointPDController(q_ref=q, kp=[400.0] * 7, kd=[10.0] * 7)
    mon = _core.JointVelocityMonitor(label="too_fast", limits=JOINT_VELOCITY_LIMITS)
    res = sim.run(ctl, monitors=[mon], duration=1.0, log_every=1)
    assert res.label == "too_fast"
    qd7 = np.abs(res.log.qd[:, 6])
    assert qd7[-1] > JOINT_VELOCITY_LIMITS[6]
    assert (qd7[:-1] <= JOINT_VELOCITY_LIMITS[6]).all()
    # the same step, slow enough, runs its duration
    slow = _core.JointPDController(q_ref=q, kp=[20.0] * 7, kd=[20.0] * 7)
    sim.reset(above_head_posture)
    assert sim.run(slow, monitors=[mon], duration=0.3).label == "duration"


@pytest.mark.parametrize("limits", [[1.0] * 6 + [0.0], [1.0] * 6 + [math.nan], [1.0] * 6])
def test_the_monitor_needs_seven_positive_limits(limits):
    with pytest.raises((ValueError, TypeError), match="limits"):
        _core.JointVelocityMonitor(label="x", limits=limits)


def test_a_skill_driving_a_joint_past_its_limit_fails_labelled(monkeypatch):
    """With joint 7 allowed 1 rad/s only, the 2.2 rad/s strokes of the drive skill end the trial
    with the failure "joint_velocity_limit"; with the data sheet's limits it succeeds."""
    import screwsim.skills.base as base

    ok = screwsim.run_trial(seed=0, task="drive", iterations=1)
    assert ok.success
    monkeypatch.setattr(base, "JOINT_VELOCITY_LIMITS",
                        np.append(JOINT_VELOCITY_LIMITS[:6], 1.0))
    r = screwsim.run_trial(seed=0, task="drive", iterations=1)
    assert not r.success and r.failure == "joint_velocity_limit"
    assert r.phases[-1].name == "stroke"
    assert r.phases[-1].detail.startswith("j7 at 1.")
