"""LIRL: SAC with MAER, LIM and MSPL composed around its update (paper §3.5, Algorithm 1).

Algorithm 1, line by line, and where each line lives:

6. a_t ~ π_φ(·|s_t), s_t = [φ(o_t); m_t; z_t, u_t] — :meth:`LIRL.act`, through
   :mod:`lirl.agents.state_encoder` (SAC's own act on the augmented encoder).
7–8. step, store (o_t, a_t, r_t, o_{t+1}) in D — the loop (:mod:`lirl.agents.training`)
   and :class:`~lirl.agents.replay.ReplayBuffer`; then :meth:`LIRL.observe`
   gives the new transition its priority (:mod:`lirl.agents.maer`) and a fresh
   MSPL uncertainty U = 0.
9. update memory M — :meth:`LIRL.observe`, :class:`~lirl.agents.memory.MemoryWriter`.
12. sample B from D — :class:`LirlSampler`: MAER's P(i) (uniform with ``maer`` off),
    each real row with its window of the K steps that follow
    (:mod:`lirl.agents.windows`).
13. augment B with imagined experiences — the world model's ``imagine`` fills
    γ_im = 30 % of the rows, rolled T = 5 steps from the batch's real o_t.
14. retrieve memories — inside the encoder: m_t is part of s_t for every row.
15. adaptive n-step returns — :class:`~lirl.agents.mspl.AdaptiveNStep` as SAC's ``target_fn``.
16. update Q_θ1, Q_θ2, V_ψ, π_φ, α — :meth:`lirl.agents.sac.SAC.update`, unchanged.
17. update the world model — its ``train_step`` on the real rows' windows.

Each part is switched off by :class:`~lirl.agents.config.LirlConfig` (``maer``,
``lim``, ``mspl``); with all three off this is SAC, update for update.

The world model (LIM, :mod:`lirl.agents.world_model`, another branch) plugs in
through :class:`WorldModel`; ``lirl.agents.world_model.build_world_model(
observation_space, action_dim, config: LirlConfig, device) -> WorldModel``
is the one name this module imports from it.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch

from lirl.agents.config import EncoderConfig, LirlConfig, RunConfig, SACConfig
from lirl.agents.encoder import Observation, make_encoder
from lirl.agents.maer import PrioritizedReplay, info_values
from lirl.agents.memory import AttentionMemory, MemoryBank, MemoryWriter, entry_size
from lirl.agents.mspl import AdaptiveNStep
from lirl.agents.replay import Batch, ReplayBuffer, UniformSampler, replay_slots
from lirl.agents.sac import SAC
from lirl.agents.sac_targets import BOOTSTRAPS
from lirl.agents.state_encoder import compose_encoder
from lirl.agents.windows import Window, gather_window


class Policy(Protocol):
    """Actions in [−1, 1]^d (B, A) for a batch of observation tensors, sampled, no grad."""

    def __call__(self, obs: Observation) -> torch.Tensor: ...


class WorldModel(Protocol):
    """What LIRL needs from LIM (§3.3). All tensors on the agent's device.

    * ``latent_dim`` — the size of z_t in s_t.
    * ``latent(obs)`` — z_t for a batch, (B, latent_dim), e.g. the posterior mean.
    * ``uncertainty(obs)`` — one number per observation, (B,), e.g. the
      prior–posterior KL (§3.1 puts it in the state).
    * ``train_step(sequences)`` — one ELBO step on real sequences: a
      :class:`~lirl.agents.windows.Window` (o_t..o_{t+K}, actions, rewards,
      termination flags, valid lengths) per real batch row; returns metrics.
    * ``imagine(obs, policy, horizon)`` — transitions rolled ``horizon`` steps
      from the latents of ``obs`` with ``policy`` acting on decoded
      observations, flat as a :class:`~lirl.agents.replay.Batch` (obs, action,
      reward, next_obs, terminated; ``env_index`` / ``slot`` −1), at least
      ``len(obs) · horizon`` rows. How often the start latents are refreshed
      (τ_update) is the model's business.
    """

    latent_dim: int

    def latent(self, obs: Observation) -> torch.Tensor: ...

    def uncertainty(self, obs: Observation) -> torch.Tensor: ...

    def train_step(self, sequences: Window) -> dict[str, float]: ...

    def imagine(self, obs: Observation, policy: Policy, horizon: int) -> Batch: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class LIRL:
    """SAC + MAER + LIM + MSPL, each optional; the agent ``lirl train --agent lirl`` builds."""

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        config: LirlConfig | None = None,
        sac_config: SACConfig | None = None,
        encoder_config: EncoderConfig | None = None,
        *,
        n_envs: int = 1,
        capacity: int = 100_000,
        world_model: WorldModel | None = None,
        device: str | torch.device = "cpu",
        name: str = "lirl",
    ) -> None:
        self.config = cfg = config or LirlConfig()
        if cfg.lim != (world_model is not None):
            raise ValueError("LIRL needs a world model exactly when lirl.lim is on")
        self.name = name
        self.world_model = world_model
        base = make_encoder(observation_space, encoder_config or EncoderConfig())
        self.memory: AttentionMemory | None = None
        self.writer: MemoryWriter | None = None
        if cfg.maer:
            size = entry_size(observation_space, action_dim, cfg.memory_pool)
            bank = MemoryBank(cfg.memory_size, size, device)
            self.memory = AttentionMemory(
                int(base.feature_dim), bank, cfg.memory_hidden, cfg.memory_embed
            )
            self.writer = MemoryWriter(
                bank, cfg.memory_pool, cfg.memory_write_ratio, cfg.memory_mean_rate
            )
        encoder = compose_encoder(base, self.memory, world_model)
        self.sac = SAC(observation_space, action_dim, sac_config, encoder_config, device, encoder)
        slots = replay_slots(capacity, n_envs)
        self.priorities = PrioritizedReplay(n_envs, slots, cfg) if cfg.maer else None
        bootstrap = BOOTSTRAPS[self.sac.config.q_target]
        self.mspl = AdaptiveNStep(cfg, n_envs, slots, bootstrap) if cfg.mspl else None
        # One window per real row serves MSPL's returns and the world model's sequences.
        self.window = cfg.horizon if cfg.mspl else cfg.imagination_horizon
        self.needs_window = cfg.mspl or world_model is not None

    @property
    def batch_size(self) -> int:
        return self.sac.batch_size

    # -- acting (line 6) -------------------------------------------------------------------
    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray:
        return self.sac.act(obs, deterministic)

    @torch.no_grad()
    def policy(self, obs: Observation) -> torch.Tensor:
        """π on tensors, for imagination rollouts."""
        action, _ = self.sac.actor(self.sac.encoder(obs))
        return action

    # -- storing (lines 8–9) ---------------------------------------------------------------
    def observe(
        self,
        obs: Any,
        action: np.ndarray,
        reward: np.ndarray,
        written: np.ndarray,
        infos: dict[str, Any],
        done: np.ndarray,
    ) -> None:
        """After ``buffer.add`` put each env's transition in slot ``written[e]``."""
        efficiency = info_values(infos, "coverage_rate", done, 0.0)
        if self.priorities is not None:
            self.priorities.record(written, efficiency)
        if self.mspl is not None:
            self.mspl.forget(written)
        if self.writer is not None:
            collided = info_values(infos, "collided", done, 0.0)
            self.writer.observe(obs, action, np.asarray(reward), efficiency, collided)

    def make_sampler(self, rng: np.random.Generator) -> LirlSampler:
        return LirlSampler(self, rng)

    # -- learning (lines 15–17) ------------------------------------------------------------
    def update(self, batch: Batch) -> dict[str, float]:
        metrics = self.sac.update(batch, self.mspl)
        if self.mspl is not None:
            metrics.update(self.mspl.stats)
        if self.world_model is not None and batch.window is not None:
            metrics.update(self.world_model.train_step(batch.window))
        return metrics

    # -- state -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {"sac": self.sac.state_dict()}
        if self.priorities is not None:
            state["priorities"] = self.priorities.state_dict()
        if self.writer is not None:
            state["memory"] = self.writer.state_dict()
        if self.mspl is not None:
            state["uncertainty"] = torch.from_numpy(self.mspl.uncertainty.copy())
        if self.world_model is not None:
            state["world_model"] = self.world_model.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sac.load_state_dict(state["sac"])
        if self.priorities is not None:
            self.priorities.load_state_dict(state["priorities"])
        if self.writer is not None:
            self.writer.load_state_dict(state["memory"])
        if self.mspl is not None:
            saved = state["uncertainty"].numpy()
            if saved.shape != self.mspl.uncertainty.shape:
                raise ValueError(
                    f"saved MSPL uncertainty is {saved.shape}, "
                    f"expected {self.mspl.uncertainty.shape}"
                )
            self.mspl.uncertainty[...] = saved
        if self.world_model is not None:
            self.world_model.load_state_dict(state["world_model"])


class LirlSampler:
    """Algorithm 1, lines 12–13: the real rows (MAER or uniform) with windows, then imagined."""

    def __init__(self, agent: LIRL, rng: np.random.Generator) -> None:
        self.agent, self.rng = agent, rng
        self.uniform = UniformSampler(rng)

    def imagined_rows(self, batch_size: int) -> int:
        if self.agent.world_model is None:
            return 0
        return round(self.agent.config.imagination_ratio * batch_size)

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch:
        agent = self.agent
        n_imagined = self.imagined_rows(batch_size)
        real = batch_size - n_imagined
        weight = None
        if agent.priorities is not None:
            env, slot, weight = agent.priorities.sample(buffer, real, self.rng, device)
        else:
            env, slot = self.uniform.indices(buffer, real)
        batch = buffer.gather(env, slot, device)
        batch.weight = weight
        if agent.needs_window:
            batch.window = gather_window(buffer, env, slot, agent.window, device)
        if agent.world_model is None or n_imagined == 0:
            return batch
        horizon = agent.config.imagination_horizon
        starts = _rows(batch.obs, slice(0, math.ceil(n_imagined / horizon)))
        imagined = agent.world_model.imagine(starts, agent.policy, horizon)
        return join(batch, _head(imagined, n_imagined))


def _rows(obs: Observation, rows: slice) -> Observation:
    return {k: v[rows] for k, v in obs.items()} if isinstance(obs, dict) else obs[rows]


def _cat(a: Observation, b: Observation) -> Observation:
    if isinstance(a, dict):
        assert isinstance(b, dict)
        return {k: torch.cat([a[k], b[k]]) for k in a}
    assert isinstance(b, torch.Tensor)
    return torch.cat([a, b])


def _head(batch: Batch, n: int) -> Batch:
    if len(batch) < n:
        raise ValueError(f"the world model imagined {len(batch)} rows, {n} were asked for")
    rows = slice(0, n)
    return Batch(
        obs=_rows(batch.obs, rows),
        action=batch.action[rows],
        reward=batch.reward[rows],
        next_obs=_rows(batch.next_obs, rows),
        terminated=batch.terminated[rows],
        env_index=batch.env_index[rows],
        slot=batch.slot[rows],
    )


def join(real: Batch, imagined: Batch) -> Batch:
    """Real rows first (their window and weights kept), imagined rows after (weight 1)."""
    weight = real.weight
    if weight is not None:
        weight = torch.cat([weight, torch.ones_like(imagined.reward)])
    return Batch(
        obs=_cat(real.obs, imagined.obs),
        action=torch.cat([real.action, imagined.action]),
        reward=torch.cat([real.reward, imagined.reward]),
        next_obs=_cat(real.next_obs, imagined.next_obs),
        terminated=torch.cat([real.terminated, imagined.terminated]),
        env_index=np.concatenate([real.env_index, np.full(len(imagined), -1)]),
        slot=np.concatenate([real.slot, np.full(len(imagined), -1)]),
        weight=weight,
        window=real.window,
    )


def build_world_model(
    observation_space: gym.Space[Any],
    action_dim: int,
    config: LirlConfig,
    device: str,
    agent: str = "lirl",
) -> WorldModel:
    """LIM's world model, from :mod:`lirl.agents.world_model` (refused clearly if absent)."""
    try:
        from lirl.agents.world_model import build_world_model as build
    except ImportError as error:
        advice = (
            "train with --no-lim" if agent == "lirl" else f"--agent {agent} cannot run without it"
        )
        raise ValueError(
            "the latent imagination module (lirl.agents.world_model.build_world_model) "
            f"is not in this checkout ({error}); {advice}"
        ) from error
    model: WorldModel = build(observation_space, action_dim, config, device)
    return model


def make_lirl(
    config: RunConfig, observation_space: gym.Space[Any], action_dim: int, device: str = "cpu"
) -> LIRL:
    """The ``lirl`` or ``mb-i`` agent of a run config (mb-i: SAC + LIM only, §4.2)."""
    world_model = None
    if config.lirl.lim:
        world_model = build_world_model(
            observation_space, action_dim, config.lirl, device, config.agent
        )
    return LIRL(
        observation_space,
        action_dim,
        config.lirl,
        config.sac,
        config.encoder,
        n_envs=config.n_envs,
        capacity=config.buffer_capacity,
        world_model=world_model,
        device=device,
        name=config.agent,
    )
