"""TrialConfig: one validated model for the API, the CLI and sweep files."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
import screwsim
from screwsim.config import ConfigError, TrialConfig, load_config, parse_assignment, run_config
from screwsim.scene import SceneConfig
from screwsim.screws import ScrewSpec


def test_nested_tables_and_dotted_keys_are_the_same_config():
    nested = TrialConfig.from_dict({"scene": {"thread_friction": 0.2, "screw": {"size": "M10"}},
                                    "protocol": {"estimate_error": 5e-4}})
    dotted = TrialConfig.from_dict({"scene.thread_friction": 0.2, "scene.screw.size": "M10",
                                    "protocol.estimate_error": 5e-4})
    assert nested == dotted
    assert nested.scene.thread_friction == 0.2 and nested.protocol.estimate_error == 5e-4


def test_screw_size_is_the_iso_screw_and_further_keys_override_its_fields():
    cfg = TrialConfig.from_dict({"scene.screw.size": "M10", "scene.screw.length": 0.03})
    assert cfg.scene.screw == ScrewSpec.iso_metric("M10", length=0.03)
    assert TrialConfig.from_dict({"scene.screw.size": "paper"}).scene.screw == ScrewSpec.paper()


def test_to_dict_is_flat_scalars_and_reads_back_to_the_same_config():
    cfg = TrialConfig.from_dict({"scene.screw.size": "M8", "protocol.head_center.z": 0.45,
                                 "options.duration": 0.3, "scene.thread_sections": 24})
    flat = cfg.to_dict()
    assert all(isinstance(v, bool | int | float | str | type(None)) for v in flat.values())
    assert flat["protocol.head_center.z"] == 0.45 and flat["scene.screw.name"] == "M8"
    assert flat["options.duration"] == 0.3 and flat["scene.thread_sections"] == 24
    assert "scene.drive_angle" not in flat and "scene.head_position.x" not in flat
    assert TrialConfig.from_dict(flat) == cfg
    assert pickle.loads(pickle.dumps(cfg)) == cfg and hash(pickle.loads(pickle.dumps(cfg))) == hash(cfg)


def test_integers_are_accepted_for_real_fields_and_stored_as_floats():
    cfg = TrialConfig.from_dict({"scene.thread_friction": 0, "options.duration": 1})
    assert type(cfg.scene.thread_friction) is float and type(cfg.options["duration"]) is float


def test_task_options_get_their_defaults_and_a_new_task_starts_from_its_own():
    assert dict(TrialConfig().options) == {"duration": 0.5}
    cfg = TrialConfig().with_changes({"options.duration": 0.2})
    assert cfg.options["duration"] == 0.2
    assert cfg.with_changes({"scene.tilt": 0.2}).options["duration"] == 0.2


def test_a_toml_file_gives_the_same_config(tmp_path):
    f = tmp_path / "trial.toml"
    f.write_text('task = "hold"\nscene.thread_friction = 0.2\n[scene.screw]\nsize = "M10"\n'
                 '[options]\nduration = 0.25\n')
    assert load_config(f) == TrialConfig.from_dict(
        {"scene.thread_friction": 0.2, "scene.screw.size": "M10", "options.duration": 0.25})
    cfg = load_config(f)
    g = tmp_path / "back.toml"
    g.write_text(cfg.to_toml())
    assert load_config(g) == cfg


def _error(data) -> ConfigError:
    with pytest.raises(ConfigError) as e:
        TrialConfig.from_dict(data)
    assert "\n" not in str(e.value)
    return e.value


def test_unknown_key_lists_the_valid_keys_and_suggests_the_closest():
    e = _error({"scene.thread_frction": 0.1})
    assert e.key == "scene.thread_frction"
    assert str(e).startswith("unknown key scene.thread_frction (did you mean "
                             "scene.thread_friction?); valid keys of scene: bearing_friction, ")
    assert "thread_stiffness" in str(e)
    assert str(_error({"foo": 1})) == ("unknown key foo; valid keys at the top level: options.*, "
                                       "protocol.*, scene.*, sensor.*, task")
    assert str(_error({"options.speed": 1})) == "unknown key options.speed; valid keys of " \
        "options: duration"
    assert _error({"protocol.head_center.w": 1}).key == "protocol.head_center.w"


def test_out_of_range_is_the_dataclass_own_message_with_the_full_key():
    with pytest.raises(ValueError) as own:
        SceneConfig(thread_friction=5.0)
    e = _error({"scene.thread_friction": 5.0})
    assert str(e) == f"scene.{own.value}" and e.key == "scene.thread_friction"
    assert str(_error({"protocol.estimate_error": 0.5})).startswith(
        "protocol.estimate_error must be a finite number in [0.0, 0.02], got 0.5")
    assert str(_error({"scene.screw.minor_radius": 0.01})).startswith(
        "scene.screw.minor_radius must be in (0, major_radius=0.005)")
    # a cross-field check of SceneConfig: the blade must fit the slot of the chosen size
    assert str(_error({"scene.screw.size": "M6"})).startswith(
        "scene.tool.blade_thickness must be less than screw.slot_width=0.0016, got 0.0016: "
        "the tool does not fit this screw's size")


def test_wrong_types_name_the_key():
    assert str(_error({"scene.thread_friction": "high"})) == \
        "scene.thread_friction must be a real number, got str"
    assert str(_error({"scene.thread_sections": 20.0})) == \
        "scene.thread_sections must be an integer, got float"
    assert str(_error({"options.duration": "long"})) == \
        "options.duration must be a real number, got str"
    assert str(_error({"scene.screw.name": 3})) == "scene.screw.name must be a string, got int"
    assert str(_error({"scene": 3})) == "scene must be a table of keys, got int"
    assert _error({"scene.screw.size": 6}).key == "scene.screw.size"


def test_bad_screw_size_and_task_list_the_choices():
    assert str(_error({"scene.screw.size": "M7"})) == (
        "scene.screw.size must be one of ['paper', 'M3', 'M4', 'M5', 'M6', 'M8', 'M10', 'M12'], "
        "got 'M7'")
    assert str(_error({"task": "dance"})).startswith("task must be one of [") and "'hold'" in str(_error({"task": "dance"}))


def test_what_the_protocol_draws_cannot_be_set_on_the_scene():
    assert str(_error({"scene.drive_angle": 1.0})) == (
        "scene.drive_angle is drawn by the protocol for each seed: set protocol.drive_angle "
        "instead")
    assert _error({"scene.head_position": [0.3, 0, 0.4]}).key == "scene.head_position"


def test_malformed_toml_names_the_file_and_the_place(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("scene.thread_friction = = 0.2\n")
    with pytest.raises(ConfigError, match=r"bad.toml: malformed TOML: .*line 1"):
        load_config(f)
    with pytest.raises(ConfigError, match=r"cannot read"):
        load_config(tmp_path / "missing.toml")


def test_assignments_are_read_as_toml_values_or_bare_strings():
    assert parse_assignment("scene.thread_friction=0.2") == ("scene.thread_friction", 0.2)
    assert parse_assignment("scene.screw.size=M8") == ("scene.screw.size", "M8")
    assert parse_assignment('scene.screw.size="M8"') == ("scene.screw.size", "M8")
    assert parse_assignment("protocol.head_center=[0.3, 0, 0.4]")[1] == [0.3, 0, 0.4]
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        parse_assignment("scene.thread_friction")


def test_run_config_is_run_trial_with_the_config_fields():
    cfg = TrialConfig.from_dict({"options.duration": 0.1, "protocol.estimate_error": 2e-4})
    a = run_config(cfg, seed=4).row()
    b = screwsim.run_trial(seed=4, task="hold", protocol=cfg.protocol, scene=cfg.scene,
                           duration=0.1).row()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b and math.isclose(a["sim_time_s"], 0.1, abs_tol=2e-3)


def test_sensor_faults_are_config_keys_that_read_back_and_reach_the_trial():
    cfg = TrialConfig.from_dict({"task": "hold", "options.duration": 0.1,
                                 "sensor.force_noise": 0.05, "sensor.force_bias.z": 0.1,
                                 "sensor": {"latency": 0.002, "joint_noise": [0, 0, 0, 0, 0, 0, 1e-4]}})
    assert cfg.sensor == screwsim.SensorConfig(force_noise=0.05, force_bias=(0, 0, 0.1),
                                               latency=0.002,
                                               joint_noise=(0, 0, 0, 0, 0, 0, 1e-4))
    flat = cfg.to_dict()
    # one number where every axis is the same, else one column per axis
    assert flat["sensor.force_noise"] == 0.05 and flat["sensor.force_bias.z"] == 0.1
    assert "sensor.force_bias" not in flat and flat["sensor.joint_noise.j7"] == 1e-4
    assert math.isinf(flat["sensor.drift_time_constant"])
    assert TrialConfig.from_dict(flat) == cfg and load_config_text(cfg.to_toml()) == cfg
    assert pickle.loads(pickle.dumps(cfg)) == cfg and cfg.key() != cfg.with_changes(
        {"sensor.force_noise": 0.0}).key()
    # the faults reach the simulation: the signals differ from a perfect sensor's
    faulty = run_config(cfg, seed=2).digest()
    perfect = run_config(cfg.with_changes({"sensor.force_noise": 0, "sensor.force_bias": 0,
                                           "sensor.latency": 0, "sensor.joint_noise": 0}),
                         seed=2).digest()
    assert faulty != perfect == run_config(TrialConfig.from_dict(
        {"task": "hold", "options.duration": 0.1}), seed=2).digest()


def load_config_text(text):
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "c.toml"
        f.write_text(text)
        return load_config(f)


@pytest.mark.parametrize("changes, key", [
    ({"sensor.force_nois": 0.1}, "sensor.force_nois"),
    ({"sensor.force_bias.q": 0.1}, "sensor.force_bias.q"),
    ({"sensor.latency.x": 0.1}, "sensor.latency.x"),
    ({"sensor.force_noise": -0.1}, "sensor.force_noise"),
    ({"sensor.joint_noise": [0.0, 1.0]}, "sensor.joint_noise"),
    ({"sensor.dropout": 1.0}, "sensor.dropout"),
    ({"sensor": 3}, "sensor"),
    ({"protocol.estimate_error_shape": "square"}, "protocol.estimate_error_shape"),
])
def test_bad_sensor_keys_name_the_key(changes, key):
    with pytest.raises(ConfigError) as e:
        TrialConfig.from_dict(changes)
    assert e.value.key == key and str(e.value).startswith(("unknown key " + key, key))


def test_a_circle_estimate_error_is_exactly_that_far_off():
    from screwsim.trial import ProtocolConfig, draw_setup

    for seed in range(10):
        s = draw_setup(seed, ProtocolConfig(estimate_error=3e-3, estimate_error_shape="circle"),
                       SceneConfig())
        d = s.head_estimate - np.asarray(s.scene.head_position)
        # exactly 3 mm in the head plane; the height error is drawn apart, within +-1 mm
        assert abs(np.hypot(d[0], d[1]) - 3e-3) < 1e-12 and abs(d[2]) <= 1e-3
        assert s.error_bound == 3e-3 and s.height_error == 1e-3
        disc = draw_setup(seed, ProtocolConfig(estimate_error=3e-3), SceneConfig())
        # the same seed draws the same screw and direction; the disc's error is not longer
        assert disc.scene == s.scene
        e = disc.head_estimate - np.asarray(disc.scene.head_position)
        assert np.hypot(e[0], e[1]) <= 3e-3 and e[2] == d[2]
