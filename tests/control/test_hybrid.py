"""The hybrid controller (hybrid.hpp): frames, bumpless phase switches, state carry, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import _core
from screwsim import control as C

NO_NULL = C.NullSpace(posture=False, d=0.0)
K_ENV = 1.0e4


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_a_line_in_a_rotated_task_frame_moves_along_the_rotated_direction():
    R_WF = _core.rotation_exp([0.3, -0.5, 1.1])
    frame = C.TaskFrame.from_pose(R_WF, [0.1, 0.2, 0.3], name="c")
    plant = LinearPlant(seed=40)
    phase = C.Phase(frame=frame, motion=C.Motion.line(direction=(0, 1, 0), distance=0.02,
                                                      speed=0.02, blend=0.1),
                    null_space=NO_NULL, duration=1.5)
    rec = plant.run(phase.controller(), 1.5)
    np.testing.assert_allclose(rec["x"][-1, :3], 0.02 * R_WF[:, 1], atol=1e-6)


def test_frame_at_control_point_is_fixed_where_the_phase_starts():
    plant = LinearPlant(seed=41)
    plant.q = np.linalg.lstsq(plant.J, np.array([0.01, 0.02, 0.03, 0.0, 0.0, 0.2]), rcond=None)[0]
    state = C.new_state()
    phase = C.Phase(frame=C.TaskFrame.at_control_point(), null_space=NO_NULL,
                    motion=C.Motion.line(direction=(1, 0, 0), distance=0.01, speed=0.01, blend=0.1))
    plant.run(phase.controller(state=state), 1.2)
    np.testing.assert_allclose(state.p_WF, [0.01, 0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(state.R_WF, _core.rotation_exp([0, 0, 0.2]), atol=1e-12)
    # x of {d} is the tool's x at the start: the line went along it
    np.testing.assert_allclose(plant.x[:3] - [0.01, 0.02, 0.03],
                               0.01 * _core.rotation_exp([0, 0, 0.2])[:, 0], atol=1e-6)


def pressing_plant(seed):
    plant = LinearPlant(seed=seed)
    plant.external = lambda x, v, t: np.array([0, 0, -K_ENV * max(x[2], 0.0), 0, 0, 0])
    return plant


def switch_position_to_force(*, carry: bool, blend_time: float):
    """Hold pressing 1.5 N by position control, then switch z to a 1 N force servo."""
    plant = pressing_plant(42)
    state = C.new_state()
    hold = C.Phase(motion=C.Motion.hold(offset=(0, 0, 1.5 / K_ENV, 0, 0, 0)), null_space=NO_NULL)
    a = plant.run(hold.controller(state=state), 2.0)
    force = C.Phase(modes=("position", "position", "force", "position", "position", "position"),
                    force=(0, 0, 1.0, 0, 0, 0), null_space=NO_NULL, blend_time=blend_time)
    b = plant.run(force.controller(state=state if carry else None), 1.0)
    tau = np.vstack([a["tau"], b["tau"]])
    n = len(a["tau"])
    jump = np.abs(tau[n] - tau[n - 1]).max()
    before = np.abs(np.diff(a["tau"][-200:], axis=0)).max()
    return jump, before, b


def test_switching_position_to_force_is_bumpless_with_a_shared_state():
    jump, before, b = switch_position_to_force(carry=True, blend_time=0.05)
    jump_raw, _, _ = switch_position_to_force(carry=False, blend_time=0.0)
    assert jump_raw > 0.05          # the two laws disagree by ~0.5 N at the tool
    assert jump < 1e-6 + 2 * before  # no step at all: the first torque is the last one
    after = np.abs(np.diff(b["tau"], axis=0)).max()
    assert after < 0.1 * jump_raw   # and the offset is blended away smoothly
    assert -b["F"][-1, 2] == pytest.approx(1.0, abs=0.02)


def test_integrals_carry_over_between_phases_with_the_same_frame_and_modes():
    def run(share):
        plant = LinearPlant(seed=43)
        plant.external = lambda x, v, t: np.array([3.0, 0, 0, 0, 0, 0])  # a constant push on x
        state = C.new_state()
        first = C.Phase(force_filter_hz=0.0, null_space=NO_NULL, wrench_feedforward=False)
        plant.run(first.controller(state=state), 6.0)  # the integral learns the push
        x_before = plant.x[0]
        rec = plant.run(first.controller(state=state if share else None), 0.5)
        return np.abs(rec["x"][:, 0] - x_before).max(), state

    dev_shared, state = run(True)
    dev_fresh, _ = run(False)
    assert np.abs(state.pid_integral[0]) > 1e-4
    assert dev_fresh > 1e-3          # a fresh integral: the push moves the tool by mm
    assert dev_shared < 0.01 * dev_fresh


def test_integrals_reset_when_the_frame_changes():
    plant = LinearPlant(seed=44)
    plant.external = lambda x, v, t: np.array([3.0, 0, 0, 0, 0, 0])
    state = C.new_state()
    plant.run(C.Phase(force_filter_hz=0.0, null_space=NO_NULL,
                      wrench_feedforward=False).controller(state=state), 2.0)
    assert np.abs(state.pid_integral[0]) > 1e-4
    other = C.TaskFrame.from_pose(Rx(0.2), [0, 0, 0])
    ctl = C.Phase(frame=other, null_space=NO_NULL).controller(state=state)
    ctl.reset(plant.state())
    np.testing.assert_array_equal(state.pid_integral, np.zeros(6))


def test_torques_saturate_at_the_actuator_limits():
    plant = LinearPlant(seed=45, tau_max=0.5)
    state = C.new_state()
    phase = C.Phase(motion=C.Motion.hold(offset=(0.05, 0, 0, 0, 0, 0)), null_space=NO_NULL,
                    blend_time=0.0)
    rec = plant.run(phase.controller(state=state), 0.05)
    assert np.abs(rec["tau"]).max() == pytest.approx(0.5)
    assert state.saturated_ticks == len(rec["tau"])


def test_aux_logs_the_filtered_wrench_in_the_task_frame_and_the_errors():
    R_WF = Rx(0.7)
    plant = LinearPlant(seed=46)
    F_W = np.array([0.5, -1.0, 2.0, 0.01, 0.02, -0.03])
    plant.external = lambda x, v, t: F_W
    phase = C.Phase(frame=C.TaskFrame.from_pose(R_WF, [0, 0, 0]), force_filter_hz=5.0,
                    null_space=NO_NULL, motion=C.Motion.hold(offset=(0.001, 0, 0, 0, 0, 0.002)))
    rec = plant.run(phase.controller(), 2.0)
    np.testing.assert_allclose(rec["aux"][-1, :3], R_WF.T @ F_W[:3], atol=1e-6)
    np.testing.assert_allclose(rec["aux"][-1, 3:6], R_WF.T @ F_W[3:], atol=1e-6)
    assert rec["aux"][0, 6] == pytest.approx(0.001)
    assert rec["aux"][0, 7] == pytest.approx(0.002)
    # the filter starts at the first sample: no start-up transient
    assert rec["aux"][0, 2] == pytest.approx(rec["aux"][-1, 2])


def test_wrench_filter_is_first_order_with_the_configured_cutoff():
    plant = LinearPlant(seed=47)
    plant.external = lambda x, v, t: np.array([0, 0, 1.0 if t > 0.1 else 0.0, 0, 0, 0])
    fc = 10.0
    phase = C.Phase(force_filter_hz=fc, null_space=NO_NULL)
    rec = plant.run(phase.controller(), 0.5)
    u, y = rec["F"][:, 2], rec["aux"][:, 2]
    alpha = 1 - math.exp(-2 * math.pi * fc * 1e-3)
    expected = np.empty_like(u)
    expected[0] = u[0]
    for k in range(1, len(u)):
        expected[k] = expected[k - 1] + alpha * (u[k] - expected[k - 1])
    np.testing.assert_allclose(y, expected, atol=1e-12)
    k63 = np.argmax(y > 1 - math.exp(-1))  # one time constant after the step
    k0 = np.argmax(u > 0.5)
    assert (k63 - k0) * 1e-3 == pytest.approx(1 / (2 * math.pi * fc), abs=1.5e-3)


def test_monitor_helpers_build_core_monitors():
    assert C.wrench_above(2, 0.3).label == "wrench_above"
    assert C.wrench_below(-1, 0.05, signal="sensor", label="lost").label == "lost"
    assert C.joint_limit(0.05).label == "joint_limit"
    assert C.travelled(0.01, direction=(1, 0, 0)).label == "travelled"
    with pytest.raises(ValueError) as e:
        C.wrench_above(6, 1.0)
    assert str(e.value) == "component must be an integer in [-2, 5], got 6"
    with pytest.raises(ValueError) as e:
        C.wrench_above(2, 1.0, signal="tool")
    assert str(e.value) == "signal must be one of ['sensor', 'world'], got 'tool'"


def test_phase_result_keeps_its_reference_after_the_next_phase():
    scene_free = LinearPlant(seed=48)
    state = C.new_state()
    line = C.Phase(motion=C.Motion.line(direction=(1, 0, 0), distance=0.01, speed=0.01, blend=0.1),
                   null_space=NO_NULL)

    class FakeRunner:  # run_phase needs only run() and log
        def __init__(self, plant):
            self.plant, self.log = plant, None

        def run(self, *, controller, monitors, duration, log_every):
            rec = self.plant.run(controller, duration)
            self.log = np.zeros((len(rec["t"]), len(_core.LOG_COLUMNS)))
            self.log[:, 0] = rec["t"]
            return "done"

    runner = FakeRunner(scene_free)
    first = C.run_phase(runner, line, state=state, duration=1.2)
    C.run_phase(runner, line, state=state, duration=1.2)  # moves the shared state on
    p, _ = first.reference_W([0.0, 1.2])
    np.testing.assert_allclose(p[1] - p[0], [0.01, 0, 0], atol=1e-12)
    np.testing.assert_allclose(p[0], [0, 0, 0], atol=1e-12)
