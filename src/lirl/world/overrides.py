"""User overrides of an :class:`EnvConfig`: named presets, TOML files and ``key=value`` pairs.

Keys are the config's own dotted field names (``robot.radius``,
``lidar.max_range``, ``episode.max_time``), the names its validation errors
use, so an error always says which key to fix. Every value is converted to
the field's type and the result is rebuilt through the dataclasses, so an
override is checked exactly like a value written in code. ``lirl eval`` and
``lirl train`` build their world with :func:`build_env_config`.

Precedence, lowest first: the scenario or map-file defaults, ``--preset``,
``--config FILE``, ``--coverage``, ``--set``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from lirl.world.config import SECTIONS, EnvConfig, ObstacleChange, path_value, replace_paths
from lirl.world.scenarios import scenario_config

TOP_LEVEL = ("cell_size", "map_seed", "start_pose", "max_map_cells", "map_size")
"""Top-level fields an override may set; the map itself comes from ``--scenario`` or ``--map``,
and ``changes`` only from a config file (a list of tables)."""


@dataclass(frozen=True)
class Preset:
    """A named set of overrides and where its values come from."""

    values: Mapping[str, Any]
    source: str


RL_CPP_STEPS, RL_CPP_STALL_STEPS, RL_CPP_DT = 50_000, 5_000, 0.5
RL_CPP_SENSOR = {
    "lidar.beams": 24,
    "lidar.observed_beams": 24,
    "lidar.field_of_view": math.radians(345.0),
}
RL_CPP_LARGE_CELL, RL_CPP_LARGE_RANGE = 0.125, 11.67
"""The rl-cpp grid (0.0375 m) and lidar range (3.5 m) magnified 10/3 times, range rounded."""
PRESETS: dict[str, Preset] = {
    "rl-cpp": Preset(
        values={
            "robot.radius": 0.15,
            "robot.tool_radius": 0.15,
            "robot.max_linear_speed": 0.26,
            "robot.max_angular_speed": 1.0,
            "episode.dt": RL_CPP_DT,
            **RL_CPP_SENSOR,
            "lidar.max_range": 3.5,
            "coverage.sensing_range": 3.5,
            "episode.max_time": RL_CPP_STEPS * RL_CPP_DT,
            "episode.max_stall_time": RL_CPP_STALL_STEPS * RL_CPP_DT,
        },
        source=(
            "the robot of Jonnarth et al. 2024 (ICML), github.com/arvijj/rl-cpp: rlm/mower_env.py "
            "defaults mower_radius 0.15 m, max_lin_vel 0.26 m/s, max_ang_vel 1 rad/s, "
            "step_size 0.5 s, 24 lidar rays over 345° to 3.5 m, exploration covers what the "
            "lidar sees; eval.py caps an episode at 50,000 steps and 5,000 steps without new "
            "coverage"
        ),
    ),
    "rl-cpp-large": Preset(
        values={
            **RL_CPP_SENSOR,
            "cell_size": RL_CPP_LARGE_CELL,
            "lidar.max_range": RL_CPP_LARGE_RANGE,
        },
        source=(
            "the rl-cpp grid and lidar magnified 10/3 times (cells of 0.125 m, 24 rays over "
            "345° to 11.67 m) for the larger robots of office, warehouse and outdoor, whose "
            "robot, speeds, episode and coverage stay: a policy trained with --preset rl-cpp "
            "sees these worlds near the scale of its rooms"
        ),
    ),
}


def matching_preset(config: EnvConfig) -> str | None:
    """The first preset whose every value ``config`` already has, or None: what a user
    passes to run a policy in the world it was trained in."""

    def same(a: Any, b: Any) -> bool:
        if isinstance(a, float) or isinstance(b, float):
            return math.isclose(a, b, rel_tol=1e-9)
        return bool(a == b)

    for name, preset in PRESETS.items():
        if all(same(path_value(config, key), v) for key, v in preset.values.items()):
            return name
    return None


def settable_keys() -> list[str]:
    """Every key ``--set`` and a config file accept (besides a file's ``changes``)."""
    keys = list(TOP_LEVEL)
    for section, kind in SECTIONS.items():
        keys += [f"{section}.{f.name}" for f in dataclasses.fields(kind)]
    return keys


def _field_type(key: str) -> Any:
    """The annotated type of dotted ``key``; an unknown key names itself and the closest match."""
    section, _, name = key.rpartition(".")
    owner = SECTIONS.get(section) if section else EnvConfig
    hints = typing.get_type_hints(owner) if owner is not None else {}
    if name not in hints or (not section and name not in TOP_LEVEL):
        close = difflib.get_close_matches(key, settable_keys(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown config key {key!r}{hint} (--help lists the keys)")
    return hints[name]


def convert(key: str, kind: Any, value: Any) -> Any:
    """``value`` (a TOML value, or the text after ``key=``) as a value of type ``kind``."""
    text = isinstance(value, str)
    args = typing.get_args(kind)
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        if type(None) in args and (value is None or (text and value.lower() == "none")):
            return None
        (inner,) = (a for a in args if a is not type(None))
        return convert(key, inner, value)
    if origin is Literal:
        if value not in args:
            raise ValueError(f"{key} must be one of {list(args)}, got {value!r}")
        return value
    if origin is tuple:
        # "0,0,0", or "[0, 0, 0]" as it is written in a run file
        items = value.strip().removeprefix("[").removesuffix("]").split(",") if text else value
        if not isinstance(items, list | tuple):
            raise ValueError(f"{key} must be a list of numbers, got {value!r}")
        element = args[0]
        return tuple(convert(key, element, v.strip() if text else v) for v in items)
    if kind is bool:
        if isinstance(value, bool):
            return value
        if text and value.lower() in ("true", "false"):
            return value.lower() == "true"
        raise ValueError(f"{key} must be true or false, got {value!r}")
    if kind in (int, float):
        return _number(key, kind, value)
    if kind is str and text:
        return value
    raise ValueError(f"{key} must be a {getattr(kind, '__name__', kind)}, got {value!r}")


def _number(key: str, kind: type, value: Any) -> int | float:
    if isinstance(value, str):
        try:
            return kind(value)
        except ValueError:
            noun = "an integer" if kind is int else "a number"
            raise ValueError(f"{key} must be {noun}, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key} must be a number, got {value!r}")
    if kind is int and not isinstance(value, int):
        raise ValueError(f"{key} must be an integer, got {value!r}")
    return kind(value)


def parse_setting(text: str) -> tuple[str, Any]:
    """``"robot.radius=0.2"`` → ``("robot.radius", 0.2)``, converted to the field's type."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ValueError(f"--set expects key=value (e.g. robot.radius=0.2), got {text!r}")
    return key, convert(key, _field_type(key), value.strip())


def read_config_file(path: str | Path) -> dict[str, Any]:
    """The overrides of a TOML file, flattened to dotted keys and converted.

    Tables are sections (``[robot]`` then ``radius = 0.2``, or ``robot.radius = 0.2``);
    ``[[changes]]`` tables list obstacle changes. YAML would need PyYAML, which lirl does not
    depend on.
    """
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        raise ValueError(f"config file {str(path)!r}: only TOML config files are read, not YAML")
    if not path.is_file():
        raise FileNotFoundError(f"config file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"config file {str(path)!r} is not valid TOML: {error}") from error
    try:
        return table_overrides(data)
    except ValueError as error:
        raise ValueError(f"config file {str(path)!r}: {error}") from error


def table_overrides(data: Mapping[str, Any]) -> dict[str, Any]:
    """A parsed TOML table of world settings as dotted keys, each converted to its type."""
    values: dict[str, Any] = {}
    for name, value in data.items():
        if name == "changes":
            values[name] = _changes(value)
        elif name in SECTIONS:
            if not isinstance(value, dict):
                raise ValueError(f"{name} must be a table of {name}.* keys, got {value!r}")
            for field_name, item in value.items():
                key = f"{name}.{field_name}"
                values[key] = convert(key, _field_type(key), item)
        elif isinstance(value, dict):
            close = difflib.get_close_matches(name, list(SECTIONS), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"unknown config section {name!r}{hint} (sections: {list(SECTIONS)})")
        else:
            values[name] = convert(name, _field_type(name), value)
    return values


def _changes(value: Any) -> tuple[ObstacleChange, ...]:
    if not isinstance(value, list) or not all(isinstance(c, dict) for c in value):
        raise ValueError("changes must be a list of tables ([[changes]] in TOML)")
    hints = typing.get_type_hints(ObstacleChange)
    changes = []
    for index, change in enumerate(value):
        unknown = sorted(set(change) - set(hints))
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r} in changes[{index}]: use {list(hints)}")
        prefix = f"changes[{index}]"
        fields = {k: convert(f"{prefix}.{k}", hints[k], v) for k, v in change.items()}
        changes.append(ObstacleChange(**fields))
    return tuple(changes)


def apply_overrides(config: EnvConfig, values: Mapping[str, Any]) -> EnvConfig:
    """``config`` with the dotted-key ``values`` set, validated by the config's own checks."""
    for key in values:
        if key != "changes":
            _field_type(key)  # an unknown key names itself before anything is built
    return replace_paths(config, values)


def apply_preset(config: EnvConfig, name: str) -> EnvConfig:
    """``config`` with a named robot or sensor (:data:`PRESETS`)."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    return replace_paths(config, PRESETS[name].values)


def build_env_config(
    *,
    scenario: str | None = None,
    map_path: str | Path | None = None,
    meters_per_pixel: float | None = None,
    preset: str | None = None,
    config_file: str | Path | None = None,
    coverage: str | None = None,
    settings: Sequence[str] = (),
) -> EnvConfig:
    """The world of a command line: a scenario or a map file, then the overrides in order."""
    if map_path is not None:
        if meters_per_pixel is None:
            raise ValueError(
                "--map needs --meters-per-pixel (the map's resolution; the rl-cpp maps use 0.0375)"
            )
        # Absolute, so a saved config finds the map from any working directory.
        base = EnvConfig.from_map_file(Path(map_path).resolve(), meters_per_pixel)
    else:
        if meters_per_pixel is not None:
            raise ValueError("--meters-per-pixel is the resolution of a --map file")
        base = scenario_config(scenario or "office")
    values: dict[str, Any] = {}
    if preset is not None:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; choose one of {sorted(PRESETS)}")
        values.update(PRESETS[preset].values)
    if config_file is not None:
        values.update(read_config_file(config_file))
    if coverage is not None:
        values["coverage.mode"] = convert("coverage.mode", _field_type("coverage.mode"), coverage)
    values.update(parse_setting(text) for text in settings)
    return apply_overrides(base, values)
