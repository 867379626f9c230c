"""Typed, validated configuration of the learners (paper §3.5, §4.2).

Config is data: one frozen dataclass per thing (encoder, SAC, DDPG, PPO, the
run), with defaults from the paper (lr 3e-4, γ = 0.99, initial α = 0.2, a
1e5-transition buffer; §4.2) or, where the paper is silent, from the CPP
literature (the encoder sizes of Jonnarth et al. 2024) and from the reference
implementations (Stable-Baselines3) the baselines are compared against.
Every config is saved with each checkpoint as a plain dict
(:func:`config_to_dict`) and rebuilt from it (:func:`config_from_dict`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, TypeVar, get_args

# One set of validators for every config in lirl.
from lirl.world.config import _positive, _require, replace_paths
from lirl.world.curriculum import CurriculumConfig

if TYPE_CHECKING:
    from lirl.agents.lim_config import LIMConfig

AgentName = Literal["sac", "ddpg", "ppo", "lirl", "mb-i"]
AGENT_NAMES: tuple[str, ...] = get_args(AgentName)
LIRL_AGENTS = ("lirl", "mb-i")  # the agents a LirlConfig applies to
DeviceName = Literal["auto", "cpu", "cuda"]
QTarget = Literal["twin_q", "value", "paper"]
NoiseKind = Literal["gaussian", "ou"]


def _positive_int(name: str, value: int) -> None:
    _require(
        isinstance(value, int) and not isinstance(value, bool) and value >= 1,
        f"{name} must be a positive integer, got {value!r}",
    )


def _unit(name: str, value: float, *, closed: bool = True) -> None:
    ok = 0.0 <= value <= 1.0 if closed else 0.0 < value < 1.0
    _require(isinstance(value, int | float) and ok, f"{name} must lie in [0, 1], got {value!r}")


@dataclass(frozen=True)
class EncoderConfig:
    """Sizes of the observation encoder (:mod:`lirl.agents.encoder`).

    Defaults follow the scale-grouped CNN of Jonnarth et al. (2024, "Learning
    coverage paths in unknown environments with deep RL"): 12→24 channels, a
    2×2 stride-2 convolution then three 3×3, a 256-unit fusion layer. Each
    scale of the multi-scale map is its own convolution group.
    """

    conv_channels: int = 24
    conv_layers: int = 3
    lidar_hidden: int = 64
    feature_dim: int = 256
    grouped: bool = True

    def __post_init__(self) -> None:
        _positive_int("encoder.conv_channels", self.conv_channels)
        _require(
            isinstance(self.conv_layers, int) and self.conv_layers >= 0,
            f"encoder.conv_layers must be a non-negative integer, got {self.conv_layers!r}",
        )
        _positive_int("encoder.lidar_hidden", self.lidar_hidden)
        _positive_int("encoder.feature_dim", self.feature_dim)


@dataclass(frozen=True)
class SACConfig:
    """Soft actor–critic (paper §3.5; Haarnoja et al. 2018).

    ``q_target`` picks the bootstrap of the Q regression:
    ``"twin_q"`` r + γ(min Q̄(s′,a′) − α log π(a′|s′)) (SAC v2, the SB3 form),
    ``"value"`` r + γ V̄_ψ(s′) (SAC v1), or ``"paper"`` the literal §3.5 form
    r + γ(V_ψ(s′) − α log π(a′|s′)). V_ψ is trained in all three (§3.5 L_V):
    MSPL's TD errors δ_t(n) = G_t(n) − V(s_t) (§3.4) need it.
    """

    learning_rate: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005
    initial_alpha: float = 0.2
    learn_alpha: bool = True
    target_entropy: float | None = None  # None: −dim(A), the SAC heuristic
    batch_size: int = 128
    hidden: tuple[int, ...] = (256, 256)
    q_target: QTarget = "twin_q"
    log_std_bounds: tuple[float, float] = (-20.0, 2.0)
    grad_clip: float | None = None
    critic_layer_norm: bool = False  # RLPD's LayerNorm critics, for prior data

    def __post_init__(self) -> None:
        _positive("sac.learning_rate", self.learning_rate)
        _unit("sac.gamma", self.gamma)
        _unit("sac.tau", self.tau)
        _positive("sac.initial_alpha", self.initial_alpha)
        _positive_int("sac.batch_size", self.batch_size)
        _require(
            len(self.hidden) >= 1 and all(isinstance(h, int) and h > 0 for h in self.hidden),
            f"sac.hidden must be positive layer widths, got {self.hidden!r}",
        )
        _require(
            self.q_target in ("twin_q", "value", "paper"),
            f"sac.q_target must be twin_q, value or paper, got {self.q_target!r}",
        )
        low, high = self.log_std_bounds
        _require(low < high, f"sac.log_std_bounds must be increasing, got {self.log_std_bounds}")
        if self.grad_clip is not None:
            _positive("sac.grad_clip", self.grad_clip)


@dataclass(frozen=True)
class DDPGConfig:
    """Deep deterministic policy gradient (Lillicrap et al. 2016; paper §4.2.2)."""

    actor_learning_rate: float = 1e-3
    critic_learning_rate: float = 1e-3
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 128
    hidden: tuple[int, ...] = (256, 256)
    noise: NoiseKind = "gaussian"
    noise_std: float = 0.1
    ou_theta: float = 0.15

    def __post_init__(self) -> None:
        _positive("ddpg.actor_learning_rate", self.actor_learning_rate)
        _positive("ddpg.critic_learning_rate", self.critic_learning_rate)
        _unit("ddpg.gamma", self.gamma)
        _unit("ddpg.tau", self.tau)
        _positive_int("ddpg.batch_size", self.batch_size)
        _require(
            self.noise in ("gaussian", "ou"),
            f"ddpg.noise must be gaussian or ou, got {self.noise!r}",
        )
        _positive("ddpg.noise_std", self.noise_std)
        _positive("ddpg.ou_theta", self.ou_theta)


@dataclass(frozen=True)
class PPOConfig:
    """Proximal policy optimisation with a clipped objective and GAE (Schulman et al. 2017)."""

    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    n_steps: int = 512  # per environment and rollout
    n_epochs: int = 10
    minibatch_size: int = 64
    entropy_coef: float = 0.0
    value_coef: float = 0.5
    max_grad_norm: float = 0.5
    initial_log_std: float = 0.0
    hidden: tuple[int, ...] = (64, 64)
    normalize_advantage: bool = True

    def __post_init__(self) -> None:
        _positive("ppo.learning_rate", self.learning_rate)
        _unit("ppo.gamma", self.gamma)
        _unit("ppo.gae_lambda", self.gae_lambda)
        _positive("ppo.clip_range", self.clip_range)
        _positive_int("ppo.n_steps", self.n_steps)
        _positive_int("ppo.n_epochs", self.n_epochs)
        _positive_int("ppo.minibatch_size", self.minibatch_size)
        _require(self.entropy_coef >= 0, f"ppo.entropy_coef must be ≥ 0, got {self.entropy_coef}")
        _positive("ppo.value_coef", self.value_coef)
        _positive("ppo.max_grad_norm", self.max_grad_norm)


@dataclass(frozen=True)
class LirlConfig:
    """LIRL's three parts on the SAC core (paper §3.2–3.4, §4.2; issue 8).

    Each part switches off alone (the ablations of Table 3). Values the paper
    gives are its own (α = 0.6, ε = 1e-5, β = 0.7, K = 5, β_U = 0.1); the
    others are ours, each named in ``docs/paper-notes.md``.
    """

    maer: bool = True  # §3.2: coverage-efficiency priorities + attention memory
    lim: bool = True  # §3.3: the world model's imagined rows and z_t in the state
    mspl: bool = True  # §3.4: adaptive n-step targets
    # MAER priorities: p_i ∝ (ΔC_i/Δt_i + ε)^α, P(i) = β p_i + (1 − β)/N.
    priority_exponent: float = 0.6
    priority_epsilon: float = 1e-5
    priority_mix: float = 0.7
    importance_exponent: float = 0.0  # w ∝ (N·P(i))^−b; 0: no correction (the paper has none)
    # MAER attention memory: K entries, m_t = Σ softmax(f(o_t)ᵀ g(M_i)) M_i.
    memory_size: int = 128
    memory_embed: int = 32
    memory_hidden: int = 64
    memory_pool: int = 4  # map thumbnail side stored per entry
    # Width of the read in s_t: P m_t, P learned (ours, issue 8 speed); None: the raw entry.
    memory_read_dim: int | None = 32
    memory_write_ratio: float = 1.5  # write when ΔC/Δt ≥ ratio × its running mean (or a collision)
    memory_mean_rate: float = 0.01  # rate of that running mean
    # MSPL: n ∈ 1..K, U ← (1 − β_U) U + β_U |δ^(1)|, n_t = argmin |δ^(n)| + λ U (n − 1).
    horizon: int = 5
    uncertainty_rate: float = 0.1
    uncertainty_weight: float = 0.5
    fixed_n: int | None = None
    # LIM's settings (T, τ_update, γ_im, β) are RunConfig.lim (lirl.agents.lim_config).

    def __post_init__(self) -> None:
        _require(
            self.priority_exponent >= 0,
            f"lirl.priority_exponent must be ≥ 0: {self.priority_exponent}",
        )
        _positive("lirl.priority_epsilon", self.priority_epsilon)
        _unit("lirl.priority_mix", self.priority_mix)
        _require(
            self.importance_exponent >= 0,
            f"lirl.importance_exponent must be ≥ 0: {self.importance_exponent}",
        )
        for name in ("memory_size", "memory_embed", "memory_hidden", "memory_pool", "horizon"):
            _positive_int(f"lirl.{name}", getattr(self, name))
        if self.memory_read_dim is not None:
            _positive_int("lirl.memory_read_dim", self.memory_read_dim)
        _positive("lirl.memory_write_ratio", self.memory_write_ratio)
        _unit("lirl.memory_mean_rate", self.memory_mean_rate)
        _unit("lirl.uncertainty_rate", self.uncertainty_rate)
        _require(
            self.uncertainty_weight >= 0,
            f"lirl.uncertainty_weight must be ≥ 0: {self.uncertainty_weight}",
        )
        if self.fixed_n is not None:
            _require(self.mspl, "lirl.fixed_n fixes MSPL's n: it needs MSPL on")
            _positive_int("lirl.fixed_n", self.fixed_n)
            _require(
                self.fixed_n <= self.horizon,
                f"lirl.fixed_n ({self.fixed_n}) must be ≤ lirl.horizon ({self.horizon})",
            )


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
    """DAgger warm start of the SAC actor with a planner as oracle (:mod:`lirl.agents.dagger`)."""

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
    from lirl.evaluation.controllers import PLANNERS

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
    checkpoint_every: int = 5_000
    keep_checkpoints: int = 2
    log_every: int = 1_000
    torch_threads: int = 1
    progress: bool = True
    device: DeviceName = "auto"  # networks and updates; "auto" is CUDA when present
    max_seconds: float | None = None  # wall-clock limit of this call, besides total_steps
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
            from lirl.agents.lim_config import LIMConfig  # it imports this module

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
    top["env_kwargs"] = dict(top.get("env_kwargs", {}))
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
        from lirl.agents.lim_config import LIMConfig  # it imports this module

        # Runs saved before the model buffer rolled imagination afresh for every batch.
        top["lim"] = _build(LIMConfig, {"rollout_every": 1, **top["lim"]})
    return _build(RunConfig, {**top, **nested})
