"""The paper's experiments as data: a file per experiment, a grid of trials per scale.

An experiment file (``lirl/experiments/specs/NAME.toml``) names its worlds, its trained
variants (each a partial run config), the planners it scores, any mid-episode changes,
the paper's figures and its claims; ``scales.toml`` gives each scale's seeds, budget,
evaluation protocol and world sizes. :func:`trials` turns them into :class:`Trial`\\ s: one
run config plus its evaluation protocol each, so any trial can be rerun with
``lirl train --config TRIAL/run.toml``. ``all`` is the union of the others; a trial two
experiments share (Table 2's LIRL on Map2 is Table 3's baseline) runs once.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from lirl.runs.config import COVERAGE_ENV, RunConfig, with_changes
from lirl.runs.config_file import (
    apply_table,
    new_run_config,
    run_world_config,
)
from lirl.world.config import EnvConfig, ObstacleChange
from lirl.world.env import effective_config, fixed_map
from lirl.world.scenarios import CANONICAL_SEEDS, SCENARIOS, scenario_config
from lirl.world.state import map_facts

SCALES = ("smoke", "small", "paper")
EVAL_SEED = 100_000  # evaluation episodes use seeds 100000+: apart from every training seed
WORLD_NAMES = {"office": "Map1", "warehouse": "Map2", "outdoor": "Map3"}


@dataclass(frozen=True)
class Protocol:
    """How a trial is scored: episodes from ``EVAL_SEED``, both action modes for learned
    agents, and (Fig. 5) the same episodes again with the obstacle changes."""

    episodes: int
    max_steps: int | None = None
    changes: tuple[ObstacleChange, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "max_steps": self.max_steps,
            "changes": [c.__dict__ for c in self.changes],
        }


@dataclass(frozen=True)
class Trial:
    """One cell of an experiment's grid: a trained variant (or a planner) on a world."""

    id: str
    variant: str  # the experiment's name for it, or the planner's name
    world: str  # office, warehouse or outdoor
    seed: int
    protocol: Protocol
    config: RunConfig | None = None  # None: a planner, evaluated only
    planner: str | None = None

    @property
    def trained(self) -> bool:
        return self.config is not None


@dataclass(frozen=True)
class Experiment:
    """An experiment file, with its includes resolved."""

    name: str
    title: str
    worlds: tuple[str, ...]
    variants: dict[str, dict[str, Any]]
    planners: tuple[str, ...] = ()
    changes: tuple[dict[str, Any], ...] = ()
    paper: dict[str, Any] = field(default_factory=dict)
    claims: tuple[dict[str, Any], ...] = ()
    parts: tuple[Experiment, ...] = ()  # the experiments ``all`` includes
    ours: tuple[str, ...] = ()  # the variants beyond the paper's, drawn apart from its agents


def experiment_names() -> list[str]:
    folder = resources.files("lirl.experiments") / "specs"
    names = [p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")]
    return sorted(n for n in names if n != "scales")


def _read(name: str) -> dict[str, Any]:
    path = Path(str(resources.files("lirl.experiments") / "specs" / f"{name}.toml"))
    if name == "scales" or not path.is_file():
        raise ValueError(f"unknown experiment {name!r}: choose one of {experiment_names()}")
    return tomllib.loads(path.read_text(encoding="utf-8"))


def load_experiment(name: str) -> Experiment:
    """The experiment of that name; ``all`` holds the others as its parts."""
    data = _read(name)
    if "include" in data:
        return _union(name, data["title"], tuple(load_experiment(n) for n in data["include"]))
    experiment = Experiment(
        name=name,
        title=data["title"],
        worlds=tuple(data["worlds"]),
        variants=dict(data.get("variants", {})),
        planners=tuple(data.get("planners", ())),
        changes=tuple(data.get("changes", ())),
        paper=dict(data.get("paper", {})),
        claims=tuple(data.get("claims", ())),
        ours=tuple(data.get("ours", ())),
    )
    strangers = sorted(set(experiment.ours) - set(experiment.variants))
    if strangers:
        raise ValueError(f"{name}: ours names no variant {strangers}")
    for claim in experiment.claims:
        named = {claim.get("agent"), claim.get("against"), *claim.get("ablations", ())} - {None}
        unknown = named - set(experiment.variants)
        if unknown:
            raise ValueError(f"{name}: claim {claim['id']!r} names no variant {sorted(unknown)}")
    return experiment


def load_experiments(names: Iterable[str]) -> Experiment:
    """The union of the named experiments (one folder's, say ``fig4`` then ``table3``): the
    experiment itself when it is one, else their parts in ``all``'s order, each once."""
    named = list(dict.fromkeys(names))
    if len(named) == 1:
        return load_experiment(named[0])
    wanted = {p.name for n in named for p in load_experiment(n).parts or (load_experiment(n),)}
    parts = tuple(p for p in load_experiment("all").parts if p.name in wanted)
    short = ", ".join(p.title.split(":")[0] for p in parts)  # "Fig. 4, Table 3"
    return _union("+".join(named), f"The paper's experiments: {short}", parts)


def _union(name: str, title: str, parts: tuple[Experiment, ...]) -> Experiment:
    return Experiment(
        name=name,
        title=title,
        worlds=tuple(dict.fromkeys(w for p in parts for w in p.worlds)),
        variants={k: v for p in parts for k, v in p.variants.items()},
        planners=tuple(dict.fromkeys(x for p in parts for x in p.planners)),
        parts=parts,
        ours=tuple(dict.fromkeys(x for p in parts for x in p.ours)),
    )


def load_scale(scale: str) -> dict[str, Any]:
    if scale not in SCALES:
        raise ValueError(f"--scale must be one of {list(SCALES)}, got {scale!r}")
    path = Path(str(resources.files("lirl.experiments") / "specs" / "scales.toml"))
    return dict(tomllib.loads(path.read_text(encoding="utf-8"))[scale])


def trials(experiment: Experiment, scale: str, seeds: int | None = None) -> list[Trial]:
    """Every trial of ``experiment`` at ``scale`` (``seeds`` overrides the scale's count)."""
    settings = load_scale(scale)
    count = settings["seeds"] if seeds is None else seeds
    if not isinstance(count, int) or count < 1:
        raise ValueError(f"--seeds must be a positive integer, got {count!r}")
    found: dict[str, Trial] = {}
    for part in experiment.parts or (experiment,):
        for world in part.worlds:
            protocol = _protocol(settings, world, part.changes)
            for variant, table in part.variants.items():
                for seed in range(count):
                    config = trial_config(table, world, seed, settings)
                    _add(found, Trial(f"{variant}-{world}-s{seed}", variant, world, seed,
                                      protocol, config))  # fmt: skip
            for planner in part.planners:
                _add(found, Trial(f"{planner}-{world}", planner, world, 0, protocol,
                                  planner=planner))  # fmt: skip
    return list(found.values())


def _add(found: dict[str, Trial], trial: Trial) -> None:
    """A trial two experiments share runs once, with every protocol either asks for."""
    held = found.get(trial.id)
    if held is None:
        found[trial.id] = trial
        return
    changes = held.protocol.changes or trial.protocol.changes
    found[trial.id] = replace(held, protocol=replace(held.protocol, changes=changes))


def world_config(world: str, settings: dict[str, Any]) -> EnvConfig:
    """The canonical map of ``world`` at the scale's size; a scaled time cap when shrunk."""
    size = (settings.get("map_size") or {}).get(world)
    config = scenario_config(world, map_seed=CANONICAL_SEEDS[world])
    if size is not None:
        episode = replace(config.episode, max_time=None)  # the cap scales with the area
        config = replace(config, map_size=float(size), episode=episode)
    return effective_config(config)


def training_world(world: str, settings: dict[str, Any]) -> EnvConfig:
    """The world a trial trains on: :func:`world_config`, its episodes ended at the scale's
    ``train_time_cap`` (a multiple of the map's ideal coverage time) where it sets one.

    A shrunk map keeps the world's hour-long floor on its time cap, which no training
    episode of a small budget reaches: a shorter training horizon gives a learning curve
    (Fig. 4), while evaluation keeps the world's own cap.
    """
    env = world_config(world, settings)
    factor = settings.get("train_time_cap")
    if factor is None:
        return env
    truth_map = fixed_map(env)
    assert truth_map is not None  # the canonical maps are fixed
    ideal = env.ideal_time(map_facts(truth_map, env).largest_reachable_area)
    return replace(env, episode=replace(env.episode, max_time=float(factor) * ideal))


def trial_config(
    variant: dict[str, Any], world: str, seed: int, settings: dict[str, Any]
) -> RunConfig:
    """The run config of a trained trial: the variant on the world, the scale's settings."""
    env = training_world(world, settings)
    config = with_changes(
        new_run_config(), {"env_id": COVERAGE_ENV, "env_kwargs": {"config": env.to_dict()}}
    )
    config = apply_table(config, settings.get("run", {}), Path.cwd())
    config = apply_table(config, variant, Path.cwd())
    return with_changes(config, {"seed": seed, "total_steps": _budget(settings, env)})


def _budget(settings: dict[str, Any], env: EnvConfig) -> int:
    """Env steps per trained trial: the scale's, or its episodes at the world's time cap."""
    if "env_steps" in settings:
        return int(settings["env_steps"])
    assert env.episode.max_time is not None
    return int(settings["episodes"]) * math.ceil(env.episode.max_time / env.episode.dt)


def _protocol(
    settings: dict[str, Any], world: str, changes: tuple[dict[str, Any], ...]
) -> Protocol:
    env = world_config(world, settings)
    return Protocol(
        episodes=int(settings["eval_episodes"]),
        max_steps=settings.get("eval_max_steps"),
        changes=tuple(_change(c, env) for c in changes),
    )


def _change(change: dict[str, Any], env: EnvConfig) -> ObstacleChange:
    """A change written in fractions of the map's side and of the episode's time cap."""
    side = env.map_size or SCENARIOS[env.scenario].size
    cap = env.episode.max_time
    assert cap is not None  # effective_config resolved it
    geometry = tuple(float(g) * side for g in change["geometry"])
    return ObstacleChange(
        time=float(change["at"]) * cap,
        kind=change["kind"],
        shape=change["shape"],
        geometry=geometry,
    )


def trial_world(trial: Trial, settings: dict[str, Any], changed: bool) -> EnvConfig:
    """The world a trial is evaluated on (the world's own time cap, not the training
    horizon), with or without the protocol's changes."""
    env = world_config(trial.world, settings)
    if trial.config is not None:
        trained = run_world_config(trial.config)
        cap = env.episode.max_time
        env = replace(trained, episode=replace(trained.episode, max_time=cap))
    return replace(env, changes=trial.protocol.changes) if changed else env
