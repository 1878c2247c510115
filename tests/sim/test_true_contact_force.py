"""The true contact force on the tool (log columns Fc_true_*: MuJoCo's contact forces on the
screwdriver plus the friction plugin's), for scoring only, against an independent path: the
perfect F/T sensor (MuJoCo's force sensor at the sensor site, gravity compensated). And the
force bands reported both ways: a sensor bias moves the true band, not the sensed one."""

from __future__ import annotations

import numpy as np
import pytest
import screwsim
from screwsim import SensorConfig


@pytest.fixture(scope="module")
def drive():
    return screwsim.run_trial(seed=0, task="drive", iterations=1)


def test_the_contact_force_on_the_tool_equals_the_perfect_sensors_reading(drive):
    """While torquing slowly, the tool below the sensor barely accelerates: the force the
    contacts put on it is what a perfect F/T sensor reads (two computations: contact forces
    and friction on one side, MuJoCo's site force sensor minus the tool's weight on the
    other). Measured: median |difference| 0.9 mN, at most 26 mN in a stroke's start."""
    s = drive.signals
    names = np.array([drive.phases[i].name for i in s["phase"]])
    stroke = names == "stroke"
    assert stroke.sum() > 50
    diff = s["wrench"][stroke, :3] - s["contact_force_true"][stroke]
    assert np.median(np.linalg.norm(diff, axis=1)) < 0.005
    assert np.abs(diff.mean(axis=0)).max() < 0.002
    assert np.abs(diff).max() < 0.1
    # and the force is real: the 5 N the blade presses along the axis
    assert np.median(s["contact_force_true"][stroke, 2]) == pytest.approx(5.0, abs=0.05)
    # before the blade touches anything (it starts 0.05 mm above the slot floor) it is zero
    assert not np.any(s["contact_force_true"][names == "start"][:2])


def test_a_sensor_bias_moves_the_true_band_and_not_the_sensed_one(drive):
    """The controller holds 5 N of what it sees: with +0.1 N of raw f_z bias in {a} (whose z
    points down the tool, so the reading of the head's push grows by 0.1 N) the sensed band
    stays at 5 N and the blade really presses 4.9 N."""
    biased = screwsim.run_trial(seed=0, task="drive", iterations=1,
                                sensor=SensorConfig(force_bias=(0.0, 0.0, 0.1)))
    for r, shift in ((drive, 0.0), (biased, -0.1)):
        m = r.metrics
        seen = (m["axial_force_cruise_min_n"] + m["axial_force_cruise_max_n"]) / 2
        true = (m["axial_force_cruise_true_min_n"] + m["axial_force_cruise_true_max_n"]) / 2
        assert seen == pytest.approx(5.0, abs=0.02)
        assert true - seen == pytest.approx(shift, abs=0.02)


def test_sliding_on_the_screw_head_the_tool_feels_coulomb_friction():
    """The tool's friction on the head (mu = 0.3, screwsim.friction) is Coulomb's, not the
    viscous damper a too-high slip speed makes of it: the true contact force while sliding
    leans back by mu. Measured over mount seeds 0-5: median |f_t| / f_n per trial 0.23-0.29
    (0.06 when the slip speed's stability floor counted the screw's mass without its
    dampers)."""
    r = screwsim.run_trial(seed=1, task="mount")
    s = r.signals
    names = np.array([r.phases[i].name for i in s["phase"]])
    F = s["contact_force_true"][names == "slide"]
    F = F[F[:, 2] > 0.5]  # pressed on the (horizontal) head
    assert len(F) > 20
    ratio = np.median(np.hypot(F[:, 0], F[:, 1]) / F[:, 2])
    assert 0.2 < ratio <= 0.31
