"""Property-based tests of the public API's boundary and the CLI's ``--set`` keys: any value,
valid or not, either runs (a hold trial of a few milliseconds) or is refused before anything
runs by the documented error naming the parameter -- ValueError / TypeError from the API,
:class:`~screwsim.config.ConfigError` from a configuration, one line and exit 2 from the CLI --
never another exception type, a traceback or a silent acceptance. Profiles: see conftest.py.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import screwsim
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from screwsim import cli
from screwsim import control as C
from screwsim.config import ConfigError, TrialConfig, parse_assignment, run_config
from screwsim.skills import DriveParams, MountParams
from screwsim.trial import TASKS, ProtocolConfig, check_task_options, task_option_names

# a trial short enough to run for every example (simulated s)
SHORT = 0.004
EXAMPLES = settings.default.max_examples


def _config_keys() -> list[str]:
    keys = set()
    for task in TASKS:
        keys |= set(TrialConfig(task=task).to_dict())
    return sorted(keys - {"task"}) + ["scene.screw.size", "scene.head_position", "seeds"]


KEYS = _config_keys()

junk = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**30), 10**30),
    st.booleans(),
    st.none(),
    st.text(max_size=6),
    st.lists(st.floats(-1e3, 1e3), max_size=4),
    st.sampled_from([1e300, -1e300, 1e-300, 0, -1, 0.0055, "M6", "yes", "paper"]),
)


def near(default):
    """Values a user would try around a default: the default, scaled by 1e-3..1e3 either
    sign, small integers -- mostly valid, some just outside the range."""
    if isinstance(default, bool):
        return st.booleans()
    if isinstance(default, int):
        return st.integers(-2, 4 * default + 8)
    if isinstance(default, float) and math.isfinite(default) and default != 0.0:
        scale = st.floats(-3, 3).map(lambda e: 10.0**e)
        sign = st.sampled_from([1.0, 1.0, 1.0, -1.0])
        return st.one_of(st.just(default), st.builds(lambda s, k: default * s * k, scale, sign))
    return st.one_of(st.floats(-1.0, 1.0), st.integers(0, 4))


def values_for(default):
    return st.one_of(near(default), near(default), near(default), junk)


def _default(key):
    return TrialConfig().to_dict().get(key, TrialConfig(task="fasten").to_dict().get(key))


def _names(key: str) -> set[str]:
    """The names an error about ``key`` may use: the key, and its field's name."""
    parts = key.split(".")
    base = parts[-2] if parts[-1] in ("x", "y", "z") or parts[-1].startswith("j") else parts[-1]
    return {key, base}


def _assert_names(message: str, key: str) -> None:
    assert any(n in message for n in _names(key)), (key, message)


def _runs_or_out_of_reach(cfg: TrialConfig) -> None:
    """A valid configuration runs: a result whose failure is None or a label (a diverged or
    otherwise failed short trial is a result too); a head the arm cannot reach in the start
    posture is the documented ValueError naming head_center."""
    if cfg.task != "hold":
        event("valid, not run (not the hold task)")
        return
    try:
        r = run_config(cfg, seed=0)
    except ValueError as e:
        assert "head_center" in str(e), str(e)
        event("valid: head out of reach (ValueError naming head_center)")
        return
    assert isinstance(r, screwsim.TrialResult)
    assert r.failure is None or isinstance(r.failure, str)
    event(f"valid: ran ({'success' if r.success else r.failure})")


@settings(max_examples=10 * EXAMPLES)
@given(data=st.data())
def test_a_config_change_is_refused_naming_its_key_or_the_trial_runs(data):
    key = data.draw(st.sampled_from(KEYS), label="key")
    val = data.draw(values_for(_default(key)), label="value")
    task = "hold" if not key.startswith("options.") else \
        next(t for t in TASKS if key in TrialConfig(task=t).to_dict())
    short = {"options.duration": SHORT} if task == "hold" else {}
    try:
        cfg = TrialConfig(task=task).with_changes({**short, key: val})
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg
        _assert_names(msg, key)
        event("invalid: ConfigError")
        return
    _runs_or_out_of_reach(cfg)


TOML_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
    st.sampled_from(["nan", "inf", "-inf", "true", "false", "yes", "[]", "[1, 2, 3]",
                     '"M6"', "M4", "paper", "0.0055", "1e300", "-1", "0", "1e-12", "{a = 1}",
                     '"', "[1,", ""]),
    st.text(alphabet="0123456789.e-+[],", max_size=8),
)


# capsys is read out (emptied) at the start of each example
@settings(max_examples=10 * EXAMPLES, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from([k for k in KEYS if not k.startswith("options.")]
                           + ["options.duration", "options.record_states", "nonsense.key"]),
       text=TOML_TEXT)
def test_the_cli_answers_any_set_with_a_result_or_one_line_and_exit_2(key, text, capsys):
    """``screwsim trial --set KEY=VALUE``: exit 2 with one line naming the key exactly when
    the configuration refuses the value; otherwise the trial runs (exit 0 or 1)."""
    capsys.readouterr()
    parsed = parse_assignment(f"{key}={text}")
    try:
        TrialConfig().with_changes({"options.duration": SHORT, parsed[0]: parsed[1]})
        refused = False
    except ConfigError:
        refused = True
    rc = cli.main(["trial", "--seed", "0", "--set", f"options.duration={SHORT}",
                   "--set", f"{key}={text}"])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if refused:
        assert rc == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("screwsim trial: error: "), err
        _assert_names(lines[0], key if key != "nonsense.key" else "nonsense")
        event("invalid: exit 2")
    else:
        # a head out of reach is bad input too: one line, exit 2
        assert rc in (0, 1) or (rc == 2 and "head_center" in err), (rc, err)
        event(f"valid: exit {rc}")


OPTION_VALUES = st.one_of(st.integers(-3, 12), st.integers(-3, 12), st.floats(-1.0, 5.0),
                          st.booleans(), st.none(), st.builds(DriveParams),
                          st.builds(MountParams), st.just(print), st.just("fast"), junk)


@settings(max_examples=10 * EXAMPLES)
@given(task=st.sampled_from(sorted(TASKS)), data=st.data())
def test_task_options_are_checked_before_the_trial_starts(task, data):
    """``run_trial(task=..., **options)``: an invalid option is refused with the error
    :func:`check_task_options` gives, naming the option, before any simulation; a valid one
    runs (the hold task, a few ms) or is accepted by the schema (the long tasks)."""
    names = task_option_names(task)
    name = data.draw(st.sampled_from(names + ["iteration", "duraton", "param", "x"]),
                     label="option")
    val = data.draw(OPTION_VALUES, label="value")
    opts = {name: val}
    if task == "hold" and name != "duration":
        opts["duration"] = SHORT
    try:
        check_task_options(task, opts)
    except (TypeError, ValueError) as e:
        with pytest.raises(type(e)) as again:
            screwsim.run_trial(seed=0, task=task, **opts)
        assert str(again.value) == str(e)
        assert name in str(e)
        event(f"invalid: {type(e).__name__}")
        return
    if task == "hold" and (name != "duration" or val <= 0.05):
        r = screwsim.run_trial(seed=0, task=task, **opts)
        assert isinstance(r, screwsim.TrialResult)
        event("valid: ran")
    else:
        event("valid: accepted")


CLASSES = [ProtocolConfig, screwsim.SceneConfig, screwsim.ScrewSpec, screwsim.ToolSpec,
           screwsim.SensorConfig, DriveParams, MountParams, C.AdmittanceGains, C.ForceGains]


@settings(max_examples=20 * EXAMPLES)
@given(cls=st.sampled_from(CLASSES), data=st.data())
def test_every_config_field_is_refused_by_name_or_accepted(cls, data):
    """Each field of each public configuration class, set alone to any value: the object
    is built, or the constructor raises ValueError / TypeError naming that field."""
    f = data.draw(st.sampled_from(dataclasses.fields(cls)), label="field")
    default = getattr(cls(), f.name)
    val = data.draw(values_for(default if isinstance(default, int | float) else 1.0),
                    label="value")
    try:
        obj = cls(**{f.name: val})
    except (TypeError, ValueError) as e:
        assert type(e) in (TypeError, ValueError, ConfigError)
        assert f.name in str(e) or f.name.split("_")[0] in str(e), (f.name, str(e))
        event("invalid")
        return
    assert isinstance(obj, cls)
    event("valid")


@settings(max_examples=4 * EXAMPLES)
@given(seeds=st.one_of(st.lists(st.integers(-2, 6), max_size=3), junk,
                       st.lists(junk, min_size=1, max_size=2), st.just(range(2))),
       workers=st.one_of(st.just(1), junk.filter(
           lambda w: not (isinstance(w, int) and not isinstance(w, bool) and 2 <= w <= 256))))
def test_run_trials_checks_its_seeds_and_workers(seeds, workers):
    try:
        table = screwsim.run_trials(seeds, task="hold", workers=workers, duration=SHORT)
    except (TypeError, ValueError) as e:
        assert "seed" in str(e) or "workers" in str(e), str(e)
        event("invalid")
        return
    assert len(table) == len(list(seeds))
    assert not len(table) or list(table["seed"]) == list(seeds)
    event("valid")
