"""One training run as data: which agent, where, how long, and everything it trains with.

:class:`RunConfig` nests the learners' configs (:mod:`lirl.learners.config`,
:mod:`lirl.learners.lirl.config`), the world (``env_id`` and ``env_kwargs``), the
curriculum, prior data and the DAgger warm start. It is saved as ``config.json`` with
every run and inside every checkpoint (:func:`config_to_dict`), rebuilt from it
(:func:`config_from_dict`), and read from and written to TOML (:mod:`lirl.runs.config_file`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar, get_args

from lirl.learners.config import (
    DDPGConfig,
    EncoderConfig,
    PPOConfig,
    SACConfig,
    _positive_int,
    _unit,
)
from lirl.learners.lirl.config import LIMConfig, LirlConfig
from lirl.planners.registry import PLANNERS
from lirl.world.config import EnvConfig, _positive, _require, replace_paths
from lirl.world.curriculum import CurriculumConfig

AgentName = Literal["sac", "ddpg", "ppo", "lirl", "mb-i"]
AGENT_NAMES: tuple[str, ...] = get_args(AgentName)
LIRL_AGENTS = ("lirl", "mb-i")  # the agents a LirlConfig applies to
COVERAGE_ENV = "lirl/Coverage-v0"  # the id whose env_kwargs hold a whole world
DeviceName = Literal["auto", "cpu", "cuda"]


@dataclass(frozen=True)
class PriorDataConfig:
    """Which planner to record, for how many episodes, and its share of each batch."""

    planner: str = "ba-star"
    episodes: int = 10
    share: float = 0.5
    capacity: int = 100_000
    seed: int = 50_000  # episode seeds seed, seed+1, …: apart from the eval seeds (10,000+)

    def __post_init__(self) -> None:
        _planner("prior_data.planner", self.planner)
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(
                f"prior_data.episodes must be a positive integer, got {self.episodes!r}"
            )
        if not 0.0 < self.share < 1.0:
            raise ValueError(f"prior_data.share must be in (0, 1), got {self.share!r}")
        if not isinstance(self.capacity, int) or self.capacity < 2:
            raise ValueError(f"prior_data.capacity must be an integer >= 2, got {self.capacity!r}")


@dataclass(frozen=True)
class DaggerConfig:
    """DAgger warm start of the SAC actor with a planner as oracle (:mod:`lirl.runs.dagger`)."""

    expert: str = "ba-star"
    iterations: int = 8
    episodes_per_iteration: int = 2
    updates_per_iteration: int = 500
    batch_size: int = 128
    expert_decay: float = 0.5  # β_i = expert_decay^i: the chance the expert's action is executed
    learning_rate: float = 3e-4
    capacity: int = 200_000
    max_episode_steps: int | None = None
    seed: int = 60_000  # episode seeds: apart from eval (10,000+) and prior data (50,000+)

    def __post_init__(self) -> None:
        _planner("dagger.expert", self.expert)
        _positive_int("dagger.iterations", self.iterations)
        _positive_int("dagger.episodes_per_iteration", self.episodes_per_iteration)
        _positive_int("dagger.updates_per_iteration", self.updates_per_iteration)
        _positive_int("dagger.batch_size", self.batch_size)
        _unit("dagger.expert_decay", self.expert_decay)
        _positive("dagger.learning_rate", self.learning_rate)
        _positive_int("dagger.capacity", self.capacity)
        if self.max_episode_steps is not None:
            _positive_int("dagger.max_episode_steps", self.max_episode_steps)


def _planner(name: str, value: str) -> None:
    _require(value in PLANNERS, f"{name} must be one of {sorted(PLANNERS)}, got {value!r}")


@dataclass(frozen=True)
class RunConfig:
    """One training run: which agent, where, how long, and how often to log and save."""

    agent: AgentName = "sac"
    env_id: str = "lirl/Office-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    total_steps: int = 100_000
    n_envs: int = 2
    vectorization: Literal["sync", "async"] = "sync"
    seed: int = 0
    buffer_capacity: int = 100_000
    learning_starts: int = 1_000
    update_every: int = 2  # env steps (summed over envs) between update rounds
    gradient_steps: int = 1  # updates per round
    eval_every: int = 10_000
    eval_episodes: int = 3
    # Map files (a folder or glob) the periodic evaluation scores instead of the run's own
    # world: a validation split to choose checkpoints/best by (runs/validation_maps.py).
    eval_maps: str | None = None
    checkpoint_every: int = 5_000
    keep_checkpoints: int = 2
    log_every: int = 1_000
    torch_threads: int = 1
    progress: bool = True
    device: DeviceName = "auto"  # networks and updates; "auto" is CUDA when present
    max_seconds: float | None = None  # wall-clock limit of this call, besides total_steps
    # The run's training wall-clock in all, summed over the calls that resumed it (its run
    # state's seconds): a time budget a killed and resumed run keeps, besides total_steps.
    total_seconds: float | None = None
    mirror: bool = False  # mirror each sampled transition left–right with p = ½ (symmetry.py)
    compile: bool = False  # torch.compile the update's losses (minutes of compiling first)
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    ddpg: DDPGConfig = field(default_factory=DDPGConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    lirl: LirlConfig = field(default_factory=LirlConfig)
    lim: LIMConfig | None = None  # the world model of lirl / mb-i (filled in for them)
    curriculum: CurriculumConfig | None = None  # training worlds; evaluation stays on env_id
    prior_data: PriorDataConfig | None = None  # planner episodes mixed into every batch
    warm_start: DaggerConfig | None = None  # DAgger-trained actor before the SAC loop
    # A checkpoint, run directory or pretrained:NAME whose weights a new run starts from.
    init_from: str | None = None
    # SAC: env steps after learning_starts in which updates train only the critic and V
    # heads (the encoder and actor, the policy, stay), so a critic brought from another
    # world (init_from) learns this one before it steers the actor.
    critic_warmup: int = 0
    # Off-policy agents: this many of the n_envs act with the policy's mean action (no
    # exploration noise), so replay holds the states the deterministic policy reaches —
    # its loops against a wall, which sampled actions escape — and the critic can price them.
    mean_action_envs: int = 0

    def __post_init__(self) -> None:
        _require(
            self.agent in AGENT_NAMES, f"agent must be one of {'|'.join(AGENT_NAMES)}: {self.agent}"
        )
        if self.agent in LIRL_AGENTS and self.lim is None:
            # Saved in full, so a later change of LIMConfig's defaults cannot change the run.
            object.__setattr__(self, "lim", LIMConfig())
        if self.agent == "mb-i":
            _require(
                self.lirl.lim and not self.lirl.maer and not self.lirl.mspl,
                "agent mb-i is SAC with the imagination module only: "
                "lirl.lim must be on, lirl.maer and lirl.mspl off",
            )
        _positive_int("total_steps", self.total_steps)
        _positive_int("n_envs", self.n_envs)
        _require(
            isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0,
            f"seed must be a non-negative integer, got {self.seed!r}",
        )
        _require(
            self.vectorization in ("sync", "async"),
            f"vectorization must be sync or async, got {self.vectorization!r}",
        )
        _positive_int("buffer_capacity", self.buffer_capacity)
        _require(
            self.buffer_capacity >= 2 * self.n_envs,
            f"buffer_capacity ({self.buffer_capacity}) must hold at least two steps per env",
        )
        _require(self.learning_starts >= 0, f"learning_starts must be ≥ 0: {self.learning_starts}")
        _positive_int("update_every", self.update_every)
        _positive_int("gradient_steps", self.gradient_steps)
        _positive_int("eval_every", self.eval_every)
        _require(self.eval_episodes >= 0, f"eval_episodes must be ≥ 0: {self.eval_episodes}")
        _require(
            self.eval_maps is None or (isinstance(self.eval_maps, str) and bool(self.eval_maps)),
            f"eval_maps must be a folder or glob of map files: {self.eval_maps!r}",
        )
        _positive_int("checkpoint_every", self.checkpoint_every)
        _positive_int("keep_checkpoints", self.keep_checkpoints)
        _positive_int("log_every", self.log_every)
        _positive_int("torch_threads", self.torch_threads)
        if self.agent in LIRL_AGENTS:
            _require(
                2 * self.lirl.horizon * self.n_envs <= self.buffer_capacity,
                f"buffer_capacity ({self.buffer_capacity}) is too small for "
                f"{self.lirl.horizon}-step windows on {self.n_envs} envs",
            )
        _require(
            self.device in ("auto", "cpu", "cuda"),
            f"device must be auto, cpu or cuda, got {self.device!r}",
        )
        if self.max_seconds is not None:
            _positive("max_seconds", self.max_seconds)
        if self.total_seconds is not None:
            _positive("total_seconds", self.total_seconds)
        _require(
            not (self.mirror and self.agent in LIRL_AGENTS),
            f"--mirror flips sampled rows; {self.agent}'s windows and imagined rows would not "
            "follow: use it with sac or ddpg",
        )
        _require(
            self.prior_data is None or self.agent in ("sac", "ddpg"),
            "prior data feeds an off-policy replay: use it with sac or ddpg, "
            f"not {self.agent} (LIRL's priorities and windows live in its own replay)",
        )
        _require(
            self.init_from is None or (isinstance(self.init_from, str) and bool(self.init_from)),
            f"init_from must be a checkpoint, run directory or pretrained:NAME: {self.init_from!r}",
        )
        _require(
            isinstance(self.critic_warmup, int) and self.critic_warmup >= 0,
            f"critic_warmup must be an integer ≥ 0: {self.critic_warmup!r}",
        )
        _require(
            self.critic_warmup == 0 or self.agent == "sac",
            f"the critic warm-up holds a SAC actor: use it with sac, not {self.agent}",
        )
        _require(
            isinstance(self.mean_action_envs, int)
            and not isinstance(self.mean_action_envs, bool)
            and 0 <= self.mean_action_envs <= self.n_envs,
            f"mean_action_envs must be an integer from 0 to n_envs ({self.n_envs}): "
            f"{self.mean_action_envs!r}",
        )
        _require(
            self.mean_action_envs == 0 or self.agent != "ppo",
            "mean-action envs feed an off-policy replay; ppo learns from its own samples only",
        )
        _require(
            self.warm_start is None or self.agent == "sac",
            f"the DAgger warm start trains a SAC actor: use it with sac, not {self.agent}",
        )


def check_trains(config: RunConfig) -> None:
    """Refuse a run that would take random steps and never update: ``learning_starts``
    beyond ``total_steps``. Checked when a run starts or resumes (a config on its way
    there, such as a benchmark's before its own step budget, may hold any pair).

    Off-policy agents only: PPO has no ``learning_starts`` (it updates after every
    rollout); a DAgger warm start trains the actor whatever the SAC loop does.
    """
    if config.agent == "ppo" or config.warm_start is not None:
        return
    _require(
        config.learning_starts <= config.total_steps,
        f"learning_starts ({config.learning_starts}) is larger than total_steps "
        f"({config.total_steps}): the run would take random steps and train nothing; "
        "lower learning_starts or raise total_steps",
    )


# The config sections each agent reads; the others change nothing for its runs.
_AGENT_SECTIONS = {
    "sac": ("sac",),
    "ddpg": ("ddpg",),
    "ppo": ("ppo",),
    "lirl": ("sac", "lirl", "lim"),
    "mb-i": ("sac", "lirl", "lim"),
}


def with_changes(config: RunConfig, changes: Mapping[str, Any]) -> RunConfig:
    """``config`` with each dotted path set to its new value (and so re-validated)."""
    return replace_paths(config, changes)


def config_differences(saved: RunConfig, wanted: RunConfig) -> dict[str, tuple[Any, Any]]:
    """Dotted path → (saved, wanted) for every setting that differs.

    The sections of the agents a run does not use (``ddpg.*`` for a SAC run)
    are left out: they change nothing.
    """
    every = {name for names in _AGENT_SECTIONS.values() for name in names}
    unused = every - set(_AGENT_SECTIONS[saved.agent])
    flat_saved, flat_wanted = _flatten(config_to_dict(saved)), _flatten(config_to_dict(wanted))
    return {
        path: (flat_saved.get(path), flat_wanted.get(path))
        for path in sorted(flat_saved.keys() | flat_wanted.keys())
        if flat_saved.get(path) != flat_wanted.get(path) and path.split(".")[0] not in unused
    }


def _flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict) and key != "env_kwargs":
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = _frozen(value)
    return out


def _frozen(value: Any) -> Any:
    """Lists as tuples at every depth, so a JSON-loaded config equals the one it saved."""
    if isinstance(value, dict):
        return {k: _frozen(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return tuple(_frozen(v) for v in value)
    return value


def config_to_dict(config: RunConfig) -> dict[str, Any]:
    """A plain, JSON- and ``weights_only``-safe dict of the run's settings."""
    return dataclasses.asdict(config)


_C = TypeVar("_C")


def _build(cls: type[_C], data: dict[str, Any]) -> _C:
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.name not in data:
            continue
        value = data[f.name]
        if isinstance(value, list):
            value = tuple(value)
        kwargs[f.name] = value
    return cls(**kwargs)


def _current_world(env_id: object, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """A whole world's settings as this version writes them: a run saved before a world
    setting existed trained with its default, so a resume must not read it as a change."""
    if env_id != COVERAGE_ENV or not isinstance(env_kwargs.get("config"), dict):
        return env_kwargs
    return {**env_kwargs, "config": EnvConfig.from_dict(env_kwargs["config"]).to_dict()}


def config_from_dict(data: dict[str, Any]) -> RunConfig:
    """Rebuild (and so re-validate) a :class:`RunConfig` saved by :func:`config_to_dict`."""
    parts = {
        "encoder": EncoderConfig,
        "sac": SACConfig,
        "ddpg": DDPGConfig,
        "ppo": PPOConfig,
        "lirl": LirlConfig,
    }
    top = {k: v for k, v in data.items() if k not in parts}
    if "lirl" in data:
        # Runs saved before lirl.memory_read_dim put the raw memory read in s_t.
        data = {**data, "lirl": {"memory_read_dim": None, **data["lirl"]}}
    nested: dict[str, Any] = {k: _build(cls, dict(data.get(k, {}))) for k, cls in parts.items()}
    top["env_kwargs"] = _current_world(top.get("env_id"), dict(top.get("env_kwargs", {})))
    if top.get("curriculum") is not None:
        top["curriculum"] = CurriculumConfig.from_dict(top["curriculum"])
    if top.get("prior_data") is not None:
        top["prior_data"] = _build(PriorDataConfig, dict(top["prior_data"]))
    if top.get("warm_start") is not None:
        top["warm_start"] = _build(DaggerConfig, dict(top["warm_start"]))
    if top.get("lim") is None and top.get("agent") in LIRL_AGENTS:
        # Runs saved before the LIM settings were stored trained the world model every update.
        top["lim"] = {"train_every": 1}
    if top.get("lim") is not None:
        # Runs saved before the model buffer rolled imagination afresh for every batch.
        top["lim"] = _build(LIMConfig, {"rollout_every": 1, **top["lim"]})
    return _build(RunConfig, {**top, **nested})
