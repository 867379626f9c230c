"""A run as a TOML file: what ``lirl config show`` writes and ``lirl train --config`` reads.

The file is :class:`~lirl.runs.config.RunConfig` itself, one table per section
(``[sac]``, ``[lirl]``, ``[lim]`` …) with the coverage world as ``[world]``; TOML has
no null, so ``"none"`` stands for an unset optional value. A file may be partial:
what it leaves out keeps its default, so a recipe holds only what it changes. Map
and curriculum paths are relative to the file. ``--set PATH=VALUE`` reaches every
leaf (``sac.gamma=0.98``, ``world.robot.radius=0.15``); an unknown path or a bad
value is one line naming the path and what it accepts.

Named recipes (the settings behind the shipped agents) live in ``lirl/configs/``;
``--config NAME`` finds them (:func:`recipe_names`).
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import typing
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w

from lirl.runs.config import COVERAGE_ENV, RunConfig, config_to_dict, with_changes
from lirl.world.config import EnvConfig
from lirl.world.curriculum import CurriculumConfig, default_curriculum
from lirl.world.env import effective_config
from lirl.world.overrides import (
    apply_overrides,
    apply_preset,
    convert,
    parse_setting,
    table_overrides,
)
from lirl.world.scenarios import scenario_config

NONE = "none"


def _tables() -> tuple[dict[str, type], dict[str, type]]:
    """RunConfig's tables, read off its fields: sections, set key by key (a partial table
    keeps the other defaults), and optional parts, built whole from their table (absent:
    the part is off). The curriculum has its own forms (:func:`read_curriculum`)."""
    hints = typing.get_type_hints(RunConfig)
    sections: dict[str, type] = {}
    parts: dict[str, type] = {}
    for f in dataclasses.fields(RunConfig):
        kind = hints[f.name]
        optional = [a for a in typing.get_args(kind) if isinstance(a, type)]
        if f.name == "curriculum":
            continue
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            sections[f.name] = kind
        elif optional and dataclasses.is_dataclass(optional[0]):
            parts[f.name] = optional[0]
    return sections, parts


SECTIONS, PARTS = _tables()

# Settings that `lirl train` gives a new run where RunConfig's own default suits code.
COMMAND_DEFAULTS: dict[str, Any] = {"eval_episodes": 1}  # one episode keeps evaluation cheap


def recipe_names() -> list[str]:
    """The run configs shipped in ``lirl/configs`` (``--config NAME``)."""
    folder = resources.files("lirl") / "configs"
    return sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )


def recipe_path(name_or_path: str | Path) -> Path:
    """A run-config file, or the shipped recipe of that name."""
    path = Path(name_or_path)
    if path.is_file() or (path.exists() and not path.is_dir()):  # /dev/stdin too
        return path
    shipped = Path(str(resources.files("lirl") / "configs" / f"{name_or_path}.toml"))
    if shipped.is_file():
        return shipped
    raise ValueError(
        f"--config {str(name_or_path)!r} is neither a file nor a shipped recipe "
        f"({', '.join(recipe_names())})"
    )


def read_run_config(source: str | Path, base: RunConfig | None = None) -> RunConfig:
    """The run of a TOML file or shipped recipe, on top of ``base`` (default:
    :func:`new_run_config`); its paths are relative to the file's folder."""
    path = recipe_path(source)
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    try:
        return apply_table(base or new_run_config(), data, path.parent)
    except (ValueError, TypeError) as error:
        raise ValueError(f"{path}: {error}") from None


def new_run_config(agent: str = "sac") -> RunConfig:
    """What ``lirl train`` starts a new run from: RunConfig's defaults for ``agent``, on the
    office world written out in full (a run records the world it trained on)."""
    office = effective_config(scenario_config("office")).to_dict()
    world = {"env_id": COVERAGE_ENV, "env_kwargs": {"config": office}}
    return with_changes(RunConfig(), {**COMMAND_DEFAULTS, **world, **agent_settings(agent)})


def agent_settings(agent: str) -> dict[str, Any]:
    """``agent`` and what it implies: mb-i is SAC with LIM only (paper §4.2)."""
    if agent == "mb-i":
        return {"agent": agent, "lirl.maer": False, "lirl.lim": True, "lirl.mspl": False}
    return {"agent": agent}


def apply_table(base: RunConfig, data: Mapping[str, Any], relative_to: Path) -> RunConfig:
    """``base`` with every value of a parsed run file set, validated as if written in code."""
    changes: dict[str, Any] = {}
    if "agent" in data:
        changes.update(agent_settings(_decode(data["agent"])))
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    for key, value in data.items():
        if key == "world":
            changes["env_id"] = data.get("env_id", COVERAGE_ENV)
            changes["env_kwargs"] = {"config": read_world(value, relative_to).to_dict()}
        elif key in SECTIONS:
            changes.update(_section(key, SECTIONS[key], value))
        elif key in PARTS:
            changes[key] = _part(key, PARTS[key], value)
        elif key == "curriculum":
            changes[key] = value  # built below, once the world is known
        elif key not in fields:
            raise ValueError(_unknown(key, [*fields, "world"]))
        elif key == "env_id" and "world" not in data:
            changes[key] = value
            changes.setdefault("env_kwargs", {})  # another env: the world's settings do not apply
        elif key == "init_from":
            changes[key] = _weights_path(_field_value(RunConfig, key, value), relative_to)
        elif key == "eval_maps":
            changes[key] = _maps_path(_field_value(RunConfig, key, value), relative_to)
        elif key != "agent":
            changes[key] = _field_value(RunConfig, key, value)
    if "prior_data" in data and "critic_layer_norm" not in data.get("sac", {}):
        changes["sac.critic_layer_norm"] = True  # RLPD's LayerNorm critics come with prior data
    curriculum = changes.pop("curriculum", None)
    config = with_changes(base, changes)
    if curriculum is not None:
        config = with_changes(
            config, {"curriculum": read_curriculum(curriculum, config, relative_to)}
        )
    return config


def read_world(table: Any, relative_to: Path) -> EnvConfig:
    """A ``[world]`` table: the scenario or map file, its ``preset`` if it names one, then
    every other key as an override."""
    if not isinstance(table, dict):
        raise ValueError(f"world must be a table of world settings, got {table!r}")
    values = dict(table)
    scenario = values.pop("scenario", "office")
    map_path, per_pixel = values.pop("map_path", NONE), values.pop("meters_per_pixel", NONE)
    if map_path != NONE:
        if per_pixel == NONE:
            raise ValueError("world.map_path needs world.meters_per_pixel (the map's resolution)")
        base = EnvConfig.from_map_file((relative_to / str(map_path)).resolve(), float(per_pixel))
    else:
        base = scenario_config(scenario)
    preset = values.pop("preset", None)
    if preset is not None:
        base = apply_preset(base, str(preset))
    return effective_config(apply_overrides(base, table_overrides(values)))


def read_curriculum(value: Any, config: RunConfig, relative_to: Path) -> CurriculumConfig | None:
    """``"default"``, ``"default:MAPS_DIR"`` (rooms, the target's variants, then the maps),
    a curriculum file, or an inline table; its map paths are relative to where it is."""
    from lirl.runs.factory import run_world  # builds an env: torch only once a run asks for it

    if value is None or value == NONE:
        return None
    if isinstance(value, str) and (value == "default" or value.startswith("default:")):
        maps = value.partition(":")[2] or None
        return default_curriculum(run_world(config), relative_to / maps if maps else None)
    if isinstance(value, str):
        path = relative_to / value
        if not path.is_file():
            raise ValueError(f"curriculum {value!r} is neither 'default' nor a file")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as error:
            raise ValueError(f"curriculum {str(path)!r}: {error}") from None
        return read_curriculum(data, config, path.parent)
    if not isinstance(value, dict):
        raise ValueError(f"curriculum must be 'default', a file or a table, got {value!r}")
    data = _decode(value)
    for stage in data.get("stages", ()):
        if isinstance(stage, dict) and isinstance(stage.get("maps"), list | tuple):
            stage["maps"] = [str((relative_to / str(m)).resolve()) for m in stage["maps"]]
    return CurriculumConfig.from_dict(data)


def write_run_config(config: RunConfig) -> str:
    """The whole resolved run as TOML that :func:`read_run_config` reads back unchanged."""
    data = config_to_dict(config)
    kwargs = data.pop("env_kwargs")
    if data["env_id"] == COVERAGE_ENV and set(kwargs) == {"config"}:
        data.pop("env_id")
        data["world"] = kwargs["config"]
    else:
        data["env_kwargs"] = kwargs
    return tomli_w.dumps(_encode(data))


def apply_settings(config: RunConfig, settings: Sequence[str]) -> RunConfig:
    """``config`` with each ``PATH=VALUE`` set (``--set``), in order, except that a setting
    the config refuses as it stands is tried again after the others: one key may need
    another (``lim.contacts=true`` needs ``lim.prior=kinematic``) in whichever order they
    were typed. A setting refused after every other is the error."""
    pending = []
    for text in settings:
        path, sep, value = text.partition("=")
        path = path.strip()
        if not sep or not path:
            raise ValueError(f"--set expects PATH=VALUE (e.g. sac.gamma=0.98), got {text!r}")
        pending.append((path, value.strip()))
    while pending:
        refused: list[tuple[str, str]] = []
        first_error: ValueError | None = None
        for path, value in pending:
            try:
                config = set_path(config, path, value)
            except ValueError as error:
                refused.append((path, value))
                first_error = first_error or error
        if first_error is not None and len(refused) == len(pending):
            raise first_error
        pending = refused
    return config


def set_path(config: RunConfig, path: str, text: str) -> RunConfig:
    """One ``--set``: the value parsed as the field's type, then validated by the config.

    Setting a key of an optional part that is off (``prior_data.planner=ba-star``) turns
    it on with its defaults for the rest, as a file's table would."""
    if path.startswith("world."):
        world = run_world_config(config)
        key, value = parse_setting(f"{path.removeprefix('world.')}={text}")
        changed = effective_config(apply_overrides(world, {key: value}))
        return with_changes(config, {"env_kwargs": {"config": changed.to_dict()}})
    if path == "agent":
        return with_changes(config, agent_settings(text))
    if path == "curriculum":
        return with_changes(config, {"curriculum": read_curriculum(text, config, Path.cwd())})
    owner, name = _owner(path)
    try:
        value = convert(f"--set {path}", typing.get_type_hints(owner)[name], text)
    except ValueError as error:
        raise ValueError(str(error)) from None
    if path == "init_from":
        value = _weights_path(value, Path.cwd())
    elif path == "eval_maps":
        value = _maps_path(value, Path.cwd())
    section = path.partition(".")[0]
    if section not in PARTS:
        return with_changes(config, {path: value})
    part = getattr(config, section)
    changes: dict[str, Any] = {
        section: dataclasses.replace(part or PARTS[section](), **{name: value})
    }
    if section == "prior_data" and part is None:
        changes["sac.critic_layer_norm"] = True  # RLPD's LayerNorm critics come with prior data
    return with_changes(config, changes)


def _weights_path(source: str | None, relative_to: Path) -> str | None:
    """A checkpoint or run path made absolute (a run finds it from any directory); a
    ``pretrained:NAME`` as written."""
    if source is None or source.startswith("pretrained:"):
        return source
    return str((relative_to / source).resolve())


def _maps_path(where: str | None, relative_to: Path) -> str | None:
    """A folder or glob of map files made absolute, so a run finds them from anywhere."""
    return None if where is None else str((relative_to / where).resolve())


def run_world_config(config: RunConfig) -> EnvConfig:
    """The coverage world a run config holds; a run on another env has none to set."""
    if config.env_id != COVERAGE_ENV or "config" not in config.env_kwargs:
        raise ValueError(
            f"world.* settings are for lirl's coverage worlds; this run trains on {config.env_id!r}"
        )
    return EnvConfig.from_dict(config.env_kwargs["config"])


def leaf_paths() -> list[str]:
    """Every path ``--set`` reaches besides ``world.*``."""
    paths = [
        f.name
        for f in dataclasses.fields(RunConfig)
        if f.name not in SECTIONS and f.name not in PARTS and f.name != "env_kwargs"
    ]
    for section, kind in {**SECTIONS, **PARTS}.items():
        paths += [f"{section}.{f.name}" for f in dataclasses.fields(kind)]
    return paths


def _owner(path: str) -> tuple[type, str]:
    section, _, name = path.rpartition(".")
    kinds = {**SECTIONS, **PARTS}
    owner = kinds.get(section) if section else RunConfig
    names = {f.name for f in dataclasses.fields(owner)} if owner is not None else set()
    if (
        owner is None
        or name not in names
        or (not section and (name in kinds or name == "env_kwargs"))
    ):
        raise ValueError(_unknown(path, [*leaf_paths(), "world.*"]))
    return owner, name


def _section(name: str, kind: type, table: Any) -> dict[str, Any]:
    """A section's table as dotted changes (its other keys keep their values)."""
    return {f"{name}.{key}": value for key, value in _checked(name, kind, table).items()}


def _part(name: str, kind: type, table: Any) -> Any:
    """An optional part built whole from its table, or None for ``"none"``."""
    return None if table == NONE else kind(**_checked(name, kind, table))


def _checked(name: str, kind: type, table: Any) -> dict[str, Any]:
    """``table`` decoded, once every key is known to be a field of ``kind``."""
    if not isinstance(table, dict):
        raise ValueError(f"{name} must be a table of {name}.* settings, got {table!r}")
    fields = [f.name for f in dataclasses.fields(kind)]
    for key in table:
        if key not in fields:
            raise ValueError(_unknown(f"{name}.{key}", [f"{name}.{f}" for f in fields]))
    return {key: _field_value(kind, key, value) for key, value in table.items()}


def _field_value(kind: type, name: str, value: Any) -> Any:
    """A TOML value as field ``name`` of ``kind`` holds it: arrays as tuples, and ``"none"``
    as None only where the field takes None (a string field may hold the word itself)."""
    if value == NONE:
        optional = type(None) in typing.get_args(typing.get_type_hints(kind)[name])
        return None if optional else value
    return _decode(value)


def _unknown(path: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(path, list(known), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown setting {path!r}{hint} (`lirl config show` lists them all)"


def _decode(value: Any) -> Any:
    """TOML's values as the config's, where no field type says otherwise (a curriculum's
    stages): ``"none"`` → None, arrays → tuples."""
    if isinstance(value, dict):
        return {k: _decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return tuple(_decode(v) for v in value)
    return None if value == NONE else value


def _encode(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _encode(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_encode(v) for v in value]
    return NONE if value is None else value
