"""Bad gains, references and shapes raise ValueError naming the parameter, its index and size.
The messages are asserted exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from screwsim import _core
from screwsim import control as C

nan = float("nan")


def message(excinfo) -> str:
    return str(excinfo.value)


@pytest.mark.parametrize("kwargs, msg", [
    ({"position": C.PositionGains(kp=[400, 400, -1, 400, 400, 400])},
     "position.kp[2] must be finite and >= 0, got -1"),
    ({"position": C.PositionGains(kv=nan)}, "position.kv must be finite"),
    ({"position": C.PositionGains(kp=[1, 2, 3])}, "position.kp must have shape (6,), got (3,)"),
    ({"position": C.PositionGains(ki=20000.0)},
     "position.ki[0] = 20000 makes the PID unstable: needs kv*kp > ki, kv*kp = 14000"),
    ({"position": C.PositionGains(integral_limit=0.0)},
     "position.integral_limit[0] must be > 0 (inf: no limit), got 0"),
    ({"impedance": C.ImpedanceGains(m_o=0.0)}, "impedance.m_o[0] must be finite and > 0, got 0"),
    ({"impedance": C.ImpedanceGains(k_s=np.zeros((6, 1)))},
     "impedance.k_s must have shape (6,), got (6, 1)"),
    ({"force_gains": C.ForceGains(ki=[0.5, 0.5, -0.5, 0.5, 0.5, 0.5])},
     "force.ki[2] must be finite and >= 0, got -0.5"),
    ({"admittance": C.AdmittanceGains(M_o=[10, 10, 10, -10, 10, 10])},
     "admittance.M_o[3] must be finite and > 0, got -10"),
    ({"null_space": C.NullSpace(k=-1.0)}, "null_space.k must be finite and >= 0, got -1"),
    ({"null_space": C.NullSpace(d=nan)}, "null_space.d must be a finite number in [-inf, inf], got nan"),
    ({"null_space": C.NullSpace(projector="svd")},
     "null_space.projector must be one of ['dynamically_consistent', 'pseudoinverse'], got 'svd'"),
    ({"force_filter_hz": -5.0}, "force_filter_hz must be finite and >= 0, got -5"),
    ({"blend_time": -0.1}, "blend_time must be finite and >= 0, got -0.1"),
    ({"modes": ("position",) * 5}, "modes must have 6 entries (one per task axis), got 5"),
    ({"modes": ("position", "stiff") + ("position",) * 4},
     "modes[1] must be 'position', 'impedance', 'force' or 'admittance', got 'stiff'"),
    ({"force": (1.0, 2.0)}, "force must have shape (6,), got (2,)"),
    ({"force": (0, 0, nan, 0, 0, 0)}, "force must be finite"),
    ({"force_ramp": -1.0}, "trajectory.force_ramp must be finite and >= 0, got -1"),
    ({"wrench_feedforward": (1, 1, 0.5, 1, 1, 1)},
     "wrench_feedforward must hold 0/1 (or bools), got 0.5 at index 2"),
    ({"orientation": "quaternion"},
     "orientation must be one of ['euler_zyx', 'rotation_vector'], got 'quaternion'"),
    ({"duration": 0.0}, "duration must be a finite number in (0.0, inf], got 0.0"),
])
def test_bad_phase_parameters_raise_value_error_naming_them(kwargs, msg):
    with pytest.raises(ValueError) as e:
        C.Phase(**kwargs)
    assert message(e) == msg


@pytest.mark.parametrize("make, msg", [
    (lambda: C.TaskFrame.from_pose(np.eye(2), [0, 0, 0]), "R_WF must have shape (3, 3), got (2, 2)"),
    (lambda: C.TaskFrame.from_pose(2 * np.eye(3), [0, 0, 0]),
     "R_WF must be a rotation matrix (orthonormal, det +1)"),
    (lambda: C.TaskFrame.from_pose(np.eye(3), [0, 0]), "p_WF must have shape (3,), got (2,)"),
    (lambda: C.Motion.line(direction=(0, 0, 0), distance=0.01, speed=0.01),
     "direction must be non-zero"),
    (lambda: C.Motion.line(direction=(1, 0, 0), distance=0.01, speed=-1.0),
     "speed must be a finite number in (0.0, inf], got -1.0"),
    (lambda: C.Motion(dp=(0, 0, 0.01), duration=1.0, blend=0.6),
     "blend must be a finite number in [0.0, 0.5], got 0.6"),
    (lambda: C.Motion.rotation(axis=(0, 0, 1), angle=nan, speed=1.0),
     "angle must be a finite number in [-inf, inf], got nan"),
    (lambda: C.Motion(offset=(0, 0, 0)), "offset must have shape (6,), got (3,)"),
])
def test_bad_frames_and_references_raise_value_error(make, msg):
    with pytest.raises(ValueError) as e:
        make()
    assert message(e) == msg


def test_core_objects_check_shapes_and_values_with_the_same_names():
    p = _core.HybridParams()
    with pytest.raises(ValueError) as e:
        p.R_WF = np.eye(4)
    assert message(e) == "R_WF must have shape (3, 3), got (4, 4)"
    p.R_WF = np.diag([1.0, 1.0, -1.0])  # a reflection
    with pytest.raises(ValueError) as e:
        _core.HybridController(params=p, trajectory=_core.TaskTrajectory())
    assert message(e) == "frame.R_WF must be a rotation matrix (orthonormal, det +1)"

    t = _core.TaskTrajectory()
    t.duration, t.blend = 1.0, 0.6
    with pytest.raises(ValueError) as e:
        t.validate()
    assert message(e) == "trajectory.blend must be <= duration / 2 = 0.5, got 0.6"
    with pytest.raises(ValueError) as e:
        t.dp_F = [0, 0, nan]
    assert message(e) == "dp_F must be finite"

    q = _core.HybridParams()
    q.admittance_uses_estimate = True
    with pytest.raises(ValueError) as e:
        _core.HybridController(params=q, trajectory=_core.TaskTrajectory())
    assert message(e) == "estimate is required when admittance_uses_estimate is true"

    with pytest.raises(ValueError) as e:
        _core.ConstantWrenchEstimate(wrench=[1, 2, 3])
    assert message(e) == "wrench must have shape (6,), got (3,)"


def test_pure_functions_check_their_arguments():
    with pytest.raises(ValueError) as e:
        _core.make_robot_state(q=np.zeros(7), qd=np.zeros(7), M=np.eye(6), bias=np.zeros(7),
                               J_WP=np.zeros((6, 7)), Jdot_qd_WP=np.zeros(6), p_WP=np.zeros(3),
                               R_WP=np.eye(3), F_ext_P_W=np.zeros(6), q_min=np.zeros(7),
                               q_max=np.zeros(7), tau_max=np.zeros(7))
    assert message(e) == "M must have shape (7, 7), got (6, 6)"
    p, s = _core.AdmittanceParams(), _core.AdmittanceState()
    with pytest.raises(ValueError) as e:
        _core.admittance_update(params=p, state=s, wrench=np.zeros(3), dt=1e-3)
    assert message(e) == "wrench must have shape (6,), got (3,)"
    with pytest.raises(ValueError) as e:
        _core.admittance_update(params=p, state=s, wrench=np.zeros(6), dt=-1e-3)
    assert message(e) == "dt must be finite and > 0, got -0.001"
    p.K_s = np.full(6, -1.0)
    with pytest.raises(ValueError) as e:
        _core.admittance_update(params=p, state=s, wrench=np.zeros(6), dt=1e-3)
    assert message(e) == "admittance.K_s[0] must be finite and >= 0, got -1"
    with pytest.raises(ValueError) as e:
        _core.screw_sigma(math.inf)
    assert message(e) == "pitch must be finite, got inf"


def test_run_phase_checks_its_arguments():
    with pytest.raises(TypeError) as e:
        C.Phase(monitors=("not a monitor",))
    assert message(e) == "monitors must be screwsim._core.Monitor objects, got str"
    with pytest.raises(ValueError) as e:
        C.run_phase(None, C.Phase(), log_every=0)
    assert message(e) == "log_every must be an integer in [1, inf], got 0"
