"""Typed, validated configuration of the learners (paper §3.5, §4.2).

Config is data: one frozen dataclass per learner (encoder, SAC, DDPG, PPO), with
defaults from the paper (lr 3e-4, γ = 0.99, initial α = 0.2; §4.2) or, where the
paper is silent, from the CPP literature (the encoder sizes of Jonnarth et al. 2024)
and from the reference implementations (Stable-Baselines3) the baselines are
compared against. A run nests them (:class:`lirl.runs.config.RunConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

# One set of validators for every config in lirl.
from lirl.world.config import _positive, _require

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
    """Sizes of the observation encoder (:mod:`lirl.learners.observation_encoder`).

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
