"""The bad inputs a new user tried (issue "No bad input passes silently"), each pinned to the
error that names the parameter: through the API (ValueError / TypeError) and the CLI (one
line, exit 2). The property-based tests in test_fuzz_api.py cover the rest of the space."""

from __future__ import annotations

import pytest
import screwsim
from screwsim import ScrewSpec, SensorConfig, cli
from screwsim.skills import DriveParams
from screwsim.trial import ProtocolConfig

API = [
    (lambda: screwsim.run_trial(seed=0, task="drive", iterations=0), ValueError, "iterations"),
    (lambda: screwsim.run_trial(seed=0, task="drive", iterations=-3), ValueError, "iterations"),
    (lambda: screwsim.run_trial(seed=0, task="drive", iterations=2.5), TypeError, "iterations"),
    (lambda: screwsim.run_trial(seed=0, task="drive", to_seat="yes"), TypeError, "to_seat"),
    (lambda: screwsim.run_trials([], task="nonexistent"), ValueError, "task"),
    (lambda: screwsim.run_trials([1, 1]), ValueError, "seeds must be distinct"),
    (lambda: screwsim.run_trials(None), TypeError, "seeds"),
    (lambda: DriveParams(target_torque=1e9), ValueError, "target_torque"),
    (lambda: SensorConfig(force_noise=1e12), ValueError, "force_noise"),
    (lambda: screwsim.SceneConfig(drive_angle=1e300), ValueError, "drive_angle"),
    (lambda: ProtocolConfig(drive_angle=1e300), ValueError, "drive_angle"),
    (lambda: screwsim.run_trial(seed=0, task="mount", params=DriveParams()), TypeError,
     "params must be a MountParams"),
    (lambda: screwsim.run_trial(seed=0, task="drive", params="fast"), TypeError,
     "params must be a DriveParams"),
    (lambda: screwsim.run_trial(seed=0, task="drive", record_every=0), ValueError,
     "record_every"),
    (lambda: screwsim.run_trial(seed=0, task="drive", record_every=-5), ValueError,
     "record_every"),
    (lambda: screwsim.run_trial(seed=0, duration=1e12), ValueError, "duration"),
    (lambda: screwsim.run_trial(seed=0, durration=0.1), TypeError, "did you mean 'duration'"),
    (lambda: ProtocolConfig(head_center=(5.0, 0.0, 0.0)), ValueError, "head_center"),
    (lambda: ScrewSpec(length=1e6), ValueError, "length"),
    (lambda: screwsim.run_trial(seed=0, sensor=SensorConfig(latency=0.0055)), ValueError,
     "sensor.latency"),
    (lambda: screwsim.build_scene(3), TypeError, "config must be a SceneConfig"),
    (lambda: screwsim.plots.plot_drive("x"), TypeError, "result must be a TrialResult"),
    (lambda: screwsim.plots.plot_wrench(None), TypeError, "log must be a PhaseLog"),
    (lambda: __import__("screwsim.video").video.write_video(None, "x.mp4"), TypeError,
     "states must be TrialStates"),
    (lambda: __import__("screwsim.validate").validate.rig(omega="fast"), TypeError, "omega"),
    (lambda: screwsim.run_config(screwsim.TrialConfig(), seed=-1), ValueError, "seed"),
]


@pytest.mark.parametrize("call, error, words", API, ids=[w for *_, w in API])
def test_the_api_refuses_it_naming_the_parameter(call, error, words):
    with pytest.raises(error) as e:
        call()
    assert type(e.value) is error
    assert words in str(e.value)


def test_a_head_the_arm_cannot_reach_names_head_center():
    """Within the reach bound but not reachable tool-down (1.3 m high: the flange would be at
    1.6 m, above the arm's 1.31 m): the task's
    start posture fails with a ValueError naming head_center, not a bare IK error."""
    with pytest.raises(ValueError, match="head_center: the head drawn for seed 0"):
        screwsim.run_trial(seed=0, duration=0.01,
                           protocol=ProtocolConfig(head_center=(0.0, 0.0, 1.3), cube_size=0.0))


CLI = [
    ("sensor.latency=0.0055", "sensor.latency"),
    ("options.duration=-1", "options.duration"),
    ("options.duration=1e12", "options.duration"),
    ("options.record_states=0", "options.record_states"),
    ("scene.screw.length=1e6", "scene.screw.length"),
    ("protocol.head_center.x=5", "head_center"),
]


@pytest.mark.parametrize("assignment, key", CLI, ids=[k for _, k in CLI])
def test_the_cli_answers_one_line_naming_the_key_and_exit_2(assignment, key, capsys):
    assert cli.main(["trial", "--seed", "0", "--set", assignment]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("screwsim trial: error: ") and key in err[0]


@pytest.mark.parametrize("assignment, key", [("options.iterations=0", "options.iterations"),
                                             ("options.record_every=0",
                                              "options.record_every"),
                                             ("options.to_seat=yes", "options.to_seat")])
def test_the_cli_refuses_drive_options_out_of_range(assignment, key, capsys):
    assert cli.main(["trial", "--seed", "0", "--task", "drive", "--set", assignment]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]


def test_every_option_of_every_built_in_task_has_a_check():
    """A new task option must come with its check (trial.TASK_OPTIONS), or it would pass
    unchecked."""
    from screwsim.trial import TASK_OPTIONS, TASKS, task_option_names

    for task in TASKS:
        assert set(TASK_OPTIONS[task]) == set(task_option_names(task)), task


def test_a_task_that_takes_any_option_gets_its_extra_options_unchecked(monkeypatch):
    """A user's task with **kwargs checks its own extra options (as run_trial let it before
    the schemas); a task without **kwargs still refuses an unknown one."""
    from screwsim import trial

    def _task_open(setup, *, duration: float = 0.1, **extra):
        return extra

    monkeypatch.setitem(trial.TASKS, "open", _task_open)
    assert trial.check_task_options("open", {"duration": 0.2, "colour": "red"}) == \
        {"duration": 0.2, "colour": "red"}
    with pytest.raises(TypeError, match="no option .durr."):
        trial.check_task_options("hold", {"durr": 1})
