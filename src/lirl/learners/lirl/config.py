"""Settings of the latent imagination module, LIM (paper §3.3), validated on construction.

The paper gives T = 5 (imagined trajectory length), τ_update = 10 env steps,
γ_im = 0.3 and β = 0.5 on the ELBO's KL term. It gives no network sizes:
those below are ours, chosen small because the world model trains beside
SAC on two CPU cores (see ``benchmarks/world_model_figures.py`` for its cost).
The config is flat (no nested dataclass) so it nests in a run's config and
round-trips through :func:`lirl.runs.config.config_to_dict` unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from lirl.learners.config import EncoderConfig, _positive_int, _unit
from lirl.world.config import _positive, _require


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
    # LIM's settings (T, τ_update, γ_im, β) are RunConfig.lim (lirl.learners.lirl.config).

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
class LIMConfig:
    """World model sizes and training, and the imagination schedule.

    ``sequence_length`` is the number of real transitions per training window;
    it defaults to ``horizon`` so the dynamics are trained over exactly the
    open-loop depth at which imagination uses them. ``start_pool`` real
    observations are encoded at each refresh; every imagined rollout starts
    from one of them. ``train_every`` spaces the world model's training steps:
    one per ``train_every`` SAC updates (Algorithm 1, line 17, has one per
    update; 1 is that reading). The default is ours, chosen by measured
    throughput (docs/paper-notes.md, docs/benchmarks.md). ``rollout_every`` spaces
    imagination the same way: one rollout of ``rollout_every`` batches' worth of
    imagined transitions into a model buffer, which each batch then draws its
    γ_im share from (MBPO, Janner et al. 2019); 1 rolls afresh for every batch.

    ``prior`` picks what the decoder predicts o_{t+1}'s maps from: ``"none"`` is the
    paper's LIM (the maps from z_{t+1} alone); ``"kinematic"`` (ours, issue 21) starts
    from o_t's maps moved by a_t (:func:`lirl.world.egocentric_warp.warp_maps`) and
    learns only the residual (:func:`lirl.learners.lirl.lim_world_model.residual_logits`);
    it needs the run's coverage world, which the warp reads. ``reward = "swept"`` makes
    the imagined reward R_area of the area the warp paints
    (:meth:`lirl.world.config.EnvConfig.area_reward`) plus the reward head, which then
    learns only the rest of r (the head alone predicts little of it: docs/benchmarks.md).
    ``contacts`` stops the warp where the obstacles the robot knows would stop it
    (:func:`lirl.world.egocentric_warp.contact_pose_change`), and makes the swept reward
    charge the world's collision penalty there.
    """

    # Paper §3.3.
    horizon: int = 5  # T
    refresh_every: int = 10  # τ_update, env steps
    imagined_share: float = 0.3  # γ_im
    beta_kl: float = 0.5  # β
    # Ours (the paper is silent).
    latent_dim: int = 32
    hidden_dim: int = 128  # GRU state and head widths
    conv_channels: int = 12  # encoder CNN, one group per map scale
    feature_dim: int = 128
    lidar_hidden: int = 32
    decoder_channels: int = 16  # channels of the last deconvolution's input
    min_std: float = 0.1  # floor on prior/posterior σ, keeps the KL finite
    # §4.2's 3e-4 is for the policy and value networks; the world model's is not given.
    learning_rate: float = 1e-3
    grad_clip: float = 100.0
    sequence_length: int = 5
    sequence_batch: int = 16
    start_pool: int = 256
    # SAC updates per world-model step; 8 chosen by measured CPU time per update on a
    # 10k-step replay (docs/benchmarks.md, "LIRL speed"); Algorithm 1 has 1
    # (docs/paper-notes.md).
    train_every: int = 8
    # Batches per imagination rollout (a model buffer, as MBPO's); chosen the same way;
    # 1: a fresh rollout per batch.
    rollout_every: int = 16
    # What o_{t+1}'s maps are predicted from (issue 21): z_{t+1} alone (the paper), or
    # the kinematic warp of o_t by a_t plus a learned residual.
    prior: Literal["none", "kinematic"] = "none"
    # What the imagined reward is (issue 21 §2): the reward head alone (the paper's LIM
    # is silent; ours), or R_area read off the warp's painted disc plus the head as a
    # residual (collisions, R_TV, what the disc misses); "swept" needs the kinematic prior.
    reward: Literal["head", "swept"] = "head"
    # Whether the warp stops the robot where the obstacles it knows would (ours): the
    # world's own motion on the finest obstacle channel; with reward "swept" such a
    # predicted collision also costs the world's collision penalty. Needs the prior.
    contacts: bool = False
    # Imagination gated by the model's error (ours, issue 21 §2): imagined rows only while
    # its one-step map error on real sequences, taken before each of its steps on them
    # (a running mean, GATE_DECAY), is below the warp's alone on the same (its own prior
    # without the residual; for the plain LIM the warp from the actions); until then
    # every row of a batch is real. Needs the run's coverage world, for the warp.
    gate: bool = False
    # z_t in the state standardised across its dimensions to unit norm (ours): the raw
    # posterior mean grows as the world model trains and outweighs φ(o_t) in the critic's
    # first layer (docs/paper-notes.md, LIM 16). Imagination reads the same state.
    latent_norm: bool = False

    def __post_init__(self) -> None:
        for name in (
            "horizon",
            "refresh_every",
            "latent_dim",
            "hidden_dim",
            "conv_channels",
            "feature_dim",
            "lidar_hidden",
            "decoder_channels",
            "sequence_length",
            "sequence_batch",
            "start_pool",
            "train_every",
            "rollout_every",
        ):
            _positive_int(f"lim.{name}", getattr(self, name))
        _unit("lim.imagined_share", self.imagined_share)
        _require(
            self.imagined_share < 1.0,
            f"lim.imagined_share must leave room for real transitions, got {self.imagined_share}",
        )
        _require(
            isinstance(self.beta_kl, int | float) and self.beta_kl >= 0,
            f"lim.beta_kl must be ≥ 0, got {self.beta_kl!r}",
        )
        _positive("lim.min_std", self.min_std)
        _positive("lim.learning_rate", self.learning_rate)
        _positive("lim.grad_clip", self.grad_clip)
        _require(
            self.prior in ("none", "kinematic"),
            f"lim.prior must be none or kinematic, got {self.prior!r}",
        )
        _require(
            self.reward in ("head", "swept"),
            f"lim.reward must be head or swept, got {self.reward!r}",
        )
        _require(
            self.reward == "head" or self.prior == "kinematic",
            "lim.reward='swept' reads R_area off the kinematic warp: set lim.prior='kinematic'",
        )
        _require(
            isinstance(self.contacts, bool),
            f"lim.contacts must be true or false, got {self.contacts!r}",
        )
        _require(isinstance(self.gate, bool), f"lim.gate must be true or false, got {self.gate!r}")
        _require(
            isinstance(self.latent_norm, bool),
            f"lim.latent_norm must be true or false, got {self.latent_norm!r}",
        )
        _require(
            not self.contacts or self.prior == "kinematic",
            "lim.contacts stops the kinematic warp at known obstacles: set lim.prior='kinematic'",
        )

    def encoder_config(self) -> EncoderConfig:
        """The world model's own encoder (not SAC's): same architecture, smaller."""
        return EncoderConfig(
            conv_channels=self.conv_channels,
            lidar_hidden=self.lidar_hidden,
            feature_dim=self.feature_dim,
        )
