"""One validated configuration of a trial, shared by the API, the CLI and sweep files.

    cfg = TrialConfig.from_dict({"task": "hold", "scene.thread_friction": 0.2,
                                 "scene": {"screw": {"size": "M8"}}, "options.duration": 0.3})
    cfg = load_config("trial.toml")                 # the same keys, in TOML
    result = run_config(cfg, seed=3)                # a TrialResult
    table = run_configs(cfg, range(20), workers=2)  # a DataFrame, one row per seed
    cfg.to_dict()    # flat {"task": ..., "protocol.cube_size": ..., "scene.screw.pitch": ...}

Keys (nested tables and dotted keys are the same thing: ``{"scene": {"tilt": 0.3}}`` is
``{"scene.tilt": 0.3}``; TOML's ``scene.tilt = 0.3`` is both):

==========================  =====================================================================
``task``                    a name in ``screwsim.trial.TASKS`` (default ``"hold"``)
``protocol.<field>``        :class:`~screwsim.ProtocolConfig`; ``protocol.head_center.x|y|z``
                            sets one component
``scene.<field>``           :class:`~screwsim.SceneConfig`, except ``head_position`` and
                            ``drive_angle``, which the protocol draws per seed
``scene.screw.size``        ``"paper"`` (default) or an ISO size ``"M3"`` .. ``"M12"``
                            (:meth:`ScrewSpec.iso_metric`); ``scene.screw.<field>`` then
                            overrides single fields of that screw
``scene.tool.<field>``      :class:`~screwsim.ToolSpec`
``sensor.<field>``          :class:`~screwsim.SensorConfig` (F/T and encoder faults; all zero,
                            the default, is a perfect sensor): a number for every axis, a list
                            (3 for the F/T fields, 7 for the joints), or one axis
                            ``sensor.force_bias.z`` / ``sensor.joint_noise.j7``
``options.<name>``          keyword options of the task (e.g. ``options.duration`` of ``hold``)
==========================  =====================================================================

The values are checked by the dataclasses themselves (their ranges live in one place); any
problem is one :class:`ConfigError` (a ``ValueError``) whose one-line message starts with the
full key, or lists the valid keys. Integers are accepted for real-valued fields.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import inspect
import json
import math
import tomllib
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from . import trial as _trial
from .scene import SceneConfig, ToolSpec
from .screws import ISO_CHEESE_HEAD, ScrewSpec
from .sensor import SensorConfig
from .trial import ProtocolConfig, TrialResult

__all__ = ["ConfigError", "TrialConfig", "flatten", "load_config", "run_config", "run_configs",
           "trial_key"]

# per-trial options that record or display, never change the outcome: not configuration
RUN_OPTIONS = frozenset({"record_states"})
# task options that take code (test hooks), not values: not configuration either
CODE_OPTIONS = frozenset({"inject"})
# scene fields the protocol draws for each seed
_DRAWN = {"head_position": "protocol.head_center (and protocol.cube_size = 0)",
          "drive_angle": "protocol.drive_angle"}
_XYZ = ("x", "y", "z")
SCREW_SIZES = ("paper", *sorted(ISO_CHEESE_HEAD, key=lambda s: int(s[1:])))


class ConfigError(ValueError):
    """A bad configuration: ``key`` is the offending dotted key (or None), the message is one
    line that starts with it."""

    def __init__(self, message: str, *, key: str | None = None):
        super().__init__(" ".join(message.split()))
        self.key = key


def _fields(cls) -> dict[str, typing.Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


_PROTOCOL = _fields(ProtocolConfig)
_SCREW = _fields(ScrewSpec)
_TOOL = _fields(ToolSpec)
_SCENE = {k: t for k, t in _fields(SceneConfig).items()
          if k not in ("screw", "tool") and k not in _DRAWN}
_SENSOR = _fields(SensorConfig)
# SensorConfig's per-axis fields: the names of their axes
_JOINTS = tuple(f"j{i}" for i in range(1, 8))
_SENSOR_AXES = {k: (_JOINTS if k.startswith("joint") else _XYZ)
                for k in _SENSOR if k not in ("drift_time_constant", "filter_cutoff", "latency",
                                              "dropout")}


def _sensor_changes(current: SensorConfig, changes: dict) -> SensorConfig:
    """``current`` with ``sensor.*`` changes (short keys: ``force_noise``, ``force_bias.z``)."""
    vals = {k: getattr(current, k) for k in _SENSOR}
    for k, val in changes.items():
        base, _, comp = k.partition(".")
        key = f"sensor.{k}"
        if base not in _SENSOR:
            raise _unknown(key, "sensor", _SENSOR)
        axes = _SENSOR_AXES.get(base)
        if comp:
            if axes is None or comp not in axes:
                valid = [f"{base}.{a}" for a in axes] if axes else [base]
                raise _unknown(key, "sensor", valid)
            vec = list(vals[base])
            vec[axes.index(comp)] = _coerce(key, float, val)
            vals[base] = tuple(vec)
        elif isinstance(val, list | tuple):
            vals[base] = tuple(float(x) if _is_int(x) else x for x in val)
        else:
            vals[base] = float(val) if _is_int(val) else val
    return _build(SensorConfig, "sensor.", vals, _SENSOR)


def _sensor_dict(sensor: SensorConfig) -> dict[str, typing.Any]:
    """Flat ``sensor.*`` columns: one number where every axis is the same, else one per axis."""
    out: dict[str, typing.Any] = {}
    for k in _SENSOR:
        val = getattr(sensor, k)
        axes = _SENSOR_AXES.get(k)
        if axes is None or len(set(val)) == 1:
            out[f"sensor.{k}"] = float(val[0]) if axes else val
        else:
            out.update({f"sensor.{k}.{a}": float(x) for a, x in zip(axes, val)})
    return out


def _is_vector(hint) -> bool:
    return typing.get_origin(hint) is tuple


def _accepts_float(hint) -> bool:
    return hint is float or float in typing.get_args(hint)


def _coerce(key: str, hint, value):
    """TOML/JSON value -> the field's type where that is lossless (int -> float, list -> tuple);
    anything else is left for the dataclass to accept or reject."""
    if hint is str and not isinstance(value, str):
        raise ConfigError(f"{key} must be a string, got {type(value).__name__}", key=key)
    if _is_vector(hint):
        if isinstance(value, list | tuple):
            return tuple(float(x) if _is_int(x) else x for x in value)
        raise ConfigError(f"{key} must be a list of {len(typing.get_args(hint))} numbers, "
                          f"got {type(value).__name__}", key=key)
    if _accepts_float(hint) and _is_int(value):
        return float(value)
    return value


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def flatten(data: Mapping, prefix: str = "") -> dict[str, typing.Any]:
    """Nested mappings -> one flat dict of dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``).
    Lists are values. A key given twice (nested and dotted) is an error."""
    out: dict[str, typing.Any] = {}
    for k, val in data.items():
        if not isinstance(k, str):
            raise ConfigError(f"keys must be strings, got {k!r}")
        key = f"{prefix}{k}"
        items = flatten(val, key + ".") if isinstance(val, Mapping) else {key: val}
        for kk, vv in items.items():
            if kk in out:
                raise ConfigError(f"{kk} is given twice", key=kk)
            out[kk] = vv
    return out


def _unknown(key: str, section: str, valid: Iterable[str]) -> ConfigError:
    valid = sorted(valid)
    name = key[len(section) + 1:] if section else key
    close = difflib.get_close_matches(name, valid, n=1)
    hint = f" (did you mean {section + '.' if section else ''}{close[0]}?)" if close else ""
    where = f"of {section}" if section else "at the top level"
    return ConfigError(f"unknown key {key}{hint}; valid keys {where}: {', '.join(valid)}",
                       key=key)


def _qualify(prefix: str, error: Exception, names: Iterable[str]) -> ConfigError:
    """A dataclass's own message (it starts with the field name) with the full key."""
    msg = str(error)
    first = msg.split(" ", 1)[0]
    if first.split(".", 1)[0] in set(names):
        return ConfigError(f"{prefix}{msg}", key=prefix + first)
    return ConfigError(f"{prefix.rstrip('.')}: {msg}", key=prefix.rstrip("."))


def _task_options(task: str) -> tuple[dict[str, inspect.Parameter], bool]:
    """The task's keyword options (name -> Parameter) but the run and code options, and
    whether it takes any (**kwargs)."""
    named, takes_any = _trial.task_parameters(task)
    return {n: p for n, p in named.items() if n not in RUN_OPTIONS | CODE_OPTIONS}, takes_any


def _apply_section(key_prefix: str, hints: dict, current: dict, changes: dict) -> dict:
    """``current`` field values updated with ``changes`` (short keys, may hold ``.x/.y/.z``)."""
    out = dict(current)
    for k, val in changes.items():
        key = key_prefix + k
        base, _, comp = k.partition(".")
        if base not in hints:
            raise _unknown(key, key_prefix.rstrip("."), _keys(hints))
        hint = hints[base]
        if comp:
            if not (_is_vector(hint) and comp in _XYZ):
                raise _unknown(key, key_prefix.rstrip("."), _keys(hints))
            vec = list(out[base])
            vec[_XYZ.index(comp)] = _coerce(key, float, val)
            out[base] = tuple(vec)
        else:
            out[base] = _coerce(key, hint, val)
    return out


def _keys(hints: dict) -> list[str]:
    out = []
    for k, h in hints.items():
        out += [f"{k}.{c}" for c in _XYZ] if _is_vector(h) else [k]
    return out


def _values(obj, hints) -> dict:
    return {k: getattr(obj, k) for k in hints}


@dataclass(frozen=True, eq=True)
class TrialConfig:
    """Everything that defines a trial but its seed.

    Attributes:
        task: a name in ``screwsim.trial.TASKS``.
        protocol: how each seed is randomized.
        scene: the scene's fixed parameters (its ``head_position`` and ``drive_angle`` are
            drawn by the protocol for each seed).
        sensor: the sensors' faults (default: perfect sensors, the paper protocol); seeded
            by the trial's seed.
        options: the task's keyword options, defaults filled in (read-only mapping).

    Build one with :meth:`from_dict`, :func:`load_config` or the constructor (then validated
    the same way); change fields with :meth:`with_changes`.
    """

    task: str = "hold"
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    options: Mapping[str, typing.Any] = field(default_factory=dict)
    sensor: SensorConfig = field(default_factory=SensorConfig)

    def __post_init__(self):
        if not isinstance(self.task, str):
            raise ConfigError(f"task must be a string, got {type(self.task).__name__}", key="task")
        if self.task not in _trial.TASKS:
            raise ConfigError(f"task must be one of {sorted(_trial.TASKS)}, got {self.task!r}",
                              key="task")
        if not isinstance(self.protocol, ProtocolConfig):
            raise ConfigError(f"protocol must be a ProtocolConfig, got "
                              f"{type(self.protocol).__name__}", key="protocol")
        if not isinstance(self.scene, SceneConfig):
            raise ConfigError(f"scene must be a SceneConfig, got {type(self.scene).__name__}",
                              key="scene")
        if not isinstance(self.sensor, SensorConfig):
            raise ConfigError(f"sensor must be a SensorConfig, got {type(self.sensor).__name__}",
                              key="sensor")
        if not isinstance(self.options, Mapping):
            raise ConfigError(f"options must be a mapping, got {type(self.options).__name__}",
                              key="options")
        known, any_ok = _task_options(self.task)
        hints = _option_hints(self.task)
        opts = {}
        for name, p in known.items():
            if name in self.options:
                hint = hints.get(name)
                opts[name] = _check_option(f"options.{name}", hint, self.options[name])
            elif p.default is inspect.Parameter.empty:
                raise ConfigError(f"options.{name} is required by task {self.task!r}",
                                  key=f"options.{name}")
            else:
                opts[name] = p.default
        for name, val in self.options.items():
            if name not in known:
                if not any_ok or name in RUN_OPTIONS:
                    raise _unknown(f"options.{name}", "options", known)
                opts[name] = val
        for name, val in opts.items():
            if not isinstance(val, bool | int | float | str | type(None)):
                raise ConfigError(f"options.{name} must be a number, a string or a boolean, "
                                  f"got {type(val).__name__}", key=f"options.{name}")
            if isinstance(val, float) and not math.isfinite(val):
                raise ConfigError(f"options.{name} must be finite, got {val!r}",
                                  key=f"options.{name}")
        for name, val in opts.items():  # the task's own schema: ranges
            try:
                _trial.check_task_options(self.task, {name: val})
            except (TypeError, ValueError) as e:
                raise _qualify("options.", e, [name]) from None
        try:
            _trial.check_sensor(self.sensor, self.scene)
        except ValueError as e:
            raise ConfigError(str(e), key="sensor.latency") from None
        object.__setattr__(self, "options", MappingProxyType(dict(sorted(opts.items()))))

    # -- building ------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, *, base: TrialConfig | None = None) -> TrialConfig:
        """A config from nested and/or dotted keys, on top of ``base`` (default: all defaults).

        Raises:
            ConfigError: an unknown key, a wrong type or a value out of range; the message
                names the key.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f"a configuration must be a mapping, got {type(data).__name__}")
        return (cls() if base is None else base).with_changes(flatten(data))

    def with_changes(self, changes: Mapping[str, typing.Any]) -> TrialConfig:
        """A copy with dotted keys changed (``{"scene.thread_friction": 0.1}``), validated.

        ``scene.screw.size`` restarts the screw from that size (other ``scene.screw.*`` keys
        in ``changes`` then apply on top); a new ``task`` restarts the options from its
        defaults.
        """
        changes = flatten(changes)
        sections: dict[str, dict] = {"protocol": {}, "scene": {}, "scene.screw": {},
                                     "scene.tool": {}, "sensor": {}, "options": {}}
        task = self.task
        for key, val in changes.items():
            if key == "task":
                task = val
                continue
            for sec in ("scene.screw", "scene.tool", "protocol", "scene", "sensor", "options"):
                if key.startswith(sec + "."):
                    sections[sec][key[len(sec) + 1:]] = val
                    break
            else:
                if key in ("protocol", "scene", "sensor", "options", "scene.screw",
                           "scene.tool"):
                    raise ConfigError(f"{key} must be a table of keys, got "
                                      f"{type(val).__name__}", key=key)
                raise _unknown(key, "", ["task", "protocol.*", "scene.*", "sensor.*",
                                         "options.*"])
        if not isinstance(task, str):
            raise ConfigError(f"task must be a string, got {type(task).__name__}", key="task")
        if task not in _trial.TASKS:
            raise ConfigError(f"task must be one of {sorted(_trial.TASKS)}, got {task!r}",
                              key="task")
        for k in sections["scene"]:
            name = k.split(".", 1)[0]
            if name in _DRAWN:
                raise ConfigError(f"scene.{name} is drawn by the protocol for each seed: set "
                                  f"{_DRAWN[name]} instead", key=f"scene.{name}")

        protocol = self.protocol
        if sections["protocol"]:
            vals = _apply_section("protocol.", _PROTOCOL, _values(protocol, _PROTOCOL),
                                  sections["protocol"])
            protocol = _build(ProtocolConfig, "protocol.", vals, _PROTOCOL)

        screw_changes = dict(sections["scene.screw"])
        screw = self.scene.screw
        if "size" in screw_changes:
            screw = _screw_of_size(screw_changes.pop("size"))
        if screw_changes:
            vals = _apply_section("scene.screw.", _SCREW, _values(screw, _SCREW), screw_changes)
            screw = _build(ScrewSpec, "scene.screw.", vals, _SCREW)
        tool = self.scene.tool
        if sections["scene.tool"]:
            vals = _apply_section("scene.tool.", _TOOL, _values(tool, _TOOL),
                                  sections["scene.tool"])
            tool = _build(ToolSpec, "scene.tool.", vals, _TOOL)
        scene = self.scene
        if sections["scene"] or screw is not scene.screw or tool is not scene.tool:
            vals = _apply_section("scene.", _SCENE, _values(scene, _SCENE), sections["scene"])
            all_scene = {**_SCENE, "screw": None, "tool": None}
            scene = _build(SceneConfig, "scene.", {**vals, "screw": screw, "tool": tool,
                                                   "head_position": scene.head_position,
                                                   "drive_angle": scene.drive_angle},
                           all_scene)

        sensor = self.sensor
        if sections["sensor"]:
            sensor = _sensor_changes(sensor, sections["sensor"])

        options = dict(self.options) if task == self.task else {}
        options.update(sections["options"])
        return TrialConfig(task=task, protocol=protocol, scene=scene, options=options,
                           sensor=sensor)

    # -- output --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, typing.Any]:
        """Flat dotted keys -> scalars (vectors split into ``.x/.y/.z``), in a fixed order:
        the columns a sweep writes. ``TrialConfig.from_dict(c.to_dict()) == c``."""
        out: dict[str, typing.Any] = {"task": self.task}
        for prefix, obj, hints in (("protocol.", self.protocol, _PROTOCOL),
                                   ("scene.", self.scene, _SCENE),
                                   ("scene.screw.", self.scene.screw, _SCREW),
                                   ("scene.tool.", self.scene.tool, _TOOL)):
            for k, h in hints.items():
                val = getattr(obj, k)
                if _is_vector(h):
                    out.update({f"{prefix}{k}.{c}": float(x) for c, x in zip(_XYZ, val)})
                else:
                    out[prefix + k] = val
        out.update(_sensor_dict(self.sensor))
        out.update({f"options.{k}": val for k, val in self.options.items()})
        return out

    def to_toml(self) -> str:
        """The config as a TOML document of dotted keys (:func:`load_config` reads it back)."""
        lines = []
        for k, val in self.to_dict().items():
            if val is None:
                continue
            lines.append(f"{k} = {_toml_value(val)}")
        return "\n".join(lines) + "\n"

    def key(self) -> str:
        """A short stable hash of :meth:`to_dict` (hex)."""
        return _digest(self.to_dict())

    def __hash__(self) -> int:
        return hash(self.key())

    def __reduce__(self):  # options is a read-only mapping proxy, which does not pickle
        return (TrialConfig, (self.task, self.protocol, self.scene, dict(self.options),
                              self.sensor))


def _option_hints(task: str) -> dict:
    """The annotations of a task's options (empty where they cannot be resolved)."""
    try:
        return typing.get_type_hints(_trial.TASKS[task])
    except Exception:  # noqa: BLE001  (an annotation we cannot read: no coercion)
        return {}


def _check_option(key: str, hint, value):
    """A task option against its annotation, for the simple ones (float, int, str, bool and
    their ``| None``); its range is the task's to check."""
    if hint is None:
        return value
    args = set(typing.get_args(hint)) or {hint}
    if value is None and type(None) in args:
        return value
    if float in args and (_is_int(value) or isinstance(value, float)):
        return float(value)
    for t in (int, str, bool):
        if t in args and isinstance(value, t) and (t is not int or _is_int(value)):
            return value
    names = {float: "a real number", int: "an integer", str: "a string", bool: "a boolean"}
    want = [names[t] for t in (float, int, str, bool) if t in args]
    if not want:
        return value
    raise ConfigError(f"{key} must be {' or '.join(want)}, got {type(value).__name__}", key=key)


def _screw_of_size(size) -> ScrewSpec:
    if not isinstance(size, str):
        raise ConfigError(f"scene.screw.size must be a string such as 'M6', got "
                          f"{type(size).__name__}", key="scene.screw.size")
    key = size.strip()
    if key.lower() == "paper":
        return ScrewSpec.paper()
    if key.upper() not in ISO_CHEESE_HEAD:
        raise ConfigError(f"scene.screw.size must be one of {list(SCREW_SIZES)}, got {size!r}",
                          key="scene.screw.size")
    return ScrewSpec.iso_metric(key)


def _build(cls, prefix: str, values: dict, names):
    try:
        return cls(**values)
    except (TypeError, ValueError) as e:
        raise _qualify(prefix, e, names) from None


def _toml_value(val) -> str:
    if isinstance(val, bool):
        return "true" if val else "false"
    if isinstance(val, str):
        return json.dumps(val)
    return repr(val)


def _finite_json(obj):
    if isinstance(obj, dict):
        return {k: _finite_json(x) for k, x in obj.items()}
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    return obj


def _digest(obj) -> str:
    obj = _finite_json(obj)  # JSON has no inf (a sensor's drift time constant): a string
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def trial_key(config: TrialConfig, seed: int) -> str:
    """The identity of one trial, (config, seed), as 20 hex digits: a sweep's resume key."""
    return _digest({"config": config.to_dict(), "seed": int(seed)})


def load_config(path: str | Path, *, table: str | None = None) -> TrialConfig:
    """Read a :class:`TrialConfig` from a TOML file (``table``: a sub-table holding it, e.g.
    ``"trial"`` in a sweep file).

    Raises:
        ConfigError: the file cannot be read, is not valid TOML, or holds a bad key or value.
    """
    data = read_toml(path)
    if table is not None:
        data = data.get(table, {})
        if not isinstance(data, Mapping):
            raise ConfigError(f"{table} must be a table of keys", key=table)
    return TrialConfig.from_dict(data)


def read_toml(path: str | Path) -> dict:
    """A TOML file as a dict; :class:`ConfigError` naming the file on any problem."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: malformed TOML: {e}") from None


def parse_assignment(text: str) -> tuple[str, typing.Any]:
    """``"scene.thread_friction=0.2"`` -> (key, value): the value is read as a TOML value
    (numbers, true/false, "strings", [lists]); a bare word that is not one is a string."""
    key, eq, raw = text.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ConfigError(f"expected KEY=VALUE, got {text!r}")
    try:
        val = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        val = raw.strip()
    return key, val


def run_config(config: TrialConfig, *, seed: int, **run_options) -> TrialResult:
    """:func:`screwsim.run_trial` for a :class:`TrialConfig` (``run_options``: e.g.
    ``record_states``, which records without changing the outcome)."""
    if not isinstance(config, TrialConfig):
        raise TypeError(f"config must be a TrialConfig, got {type(config).__name__}")
    unknown = set(run_options) - RUN_OPTIONS
    if unknown:
        raise TypeError(f"unexpected run option(s) {sorted(unknown)}; valid: {sorted(RUN_OPTIONS)}")
    run_options = {k: val for k, val in run_options.items() if val is not None}
    return _trial.run_trial(seed=seed, task=config.task, protocol=config.protocol,
                            scene=config.scene, sensor=_sensor_or_none(config),
                            **config.options, **run_options)


def _sensor_or_none(config: TrialConfig) -> SensorConfig | None:
    return config.sensor if config.sensor.enabled else None


def run_configs(config: TrialConfig, seeds: Iterable[int], *, workers: int = 1,
                progress: bool = False):
    """:func:`screwsim.run_trials` for a :class:`TrialConfig`: a DataFrame, one row per seed."""
    if not isinstance(config, TrialConfig):
        raise TypeError(f"config must be a TrialConfig, got {type(config).__name__}")
    return _trial.run_trials(seeds, task=config.task, workers=workers, protocol=config.protocol,
                             scene=config.scene, sensor=_sensor_or_none(config),
                             progress=progress, **config.options)
