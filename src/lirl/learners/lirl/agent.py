"""LIRL: SAC with MAER, LIM and MSPL composed around its update (paper §3.5, Algorithm 1).

Algorithm 1, line by line, and where each line lives:

6. a_t ~ π_φ(·|s_t), s_t = [φ(o_t); m_t; z_t, u_t] — :meth:`LIRL.act`, through
   :mod:`lirl.learners.lirl.state_encoder` (SAC's own act on the augmented encoder).
7–8. step, store (o_t, a_t, r_t, o_{t+1}) in D — the loop (:mod:`lirl.runs.training_loop`)
   and :class:`~lirl.learners.replay.ReplayBuffer`; then :meth:`LIRL.observe`
   gives the new transition its priority (:mod:`lirl.learners.lirl.maer_priorities`) and a fresh
   MSPL uncertainty U = 0.
9. update memory M — :meth:`LIRL.observe`, :class:`~lirl.learners.lirl.maer_memory.MemoryWriter`.
12. sample B from D — :class:`LirlSampler`: MAER's P(i) (uniform with ``maer`` off),
    each real row with its window of the K steps that follow
    (:mod:`lirl.learners.replay_windows`).
13. augment B with imagined experiences — :class:`~lirl.learners.lirl.lim_imagination.Imagination`
    fills round(γ_im·B) rows (γ_im = 0.3) from its model buffer, rolled T = 5 steps
    every ``lim.rollout_every`` batches from starts refreshed every τ_update = 10 env
    steps (counted by :meth:`LIRL.observe`).
14. retrieve memories — inside the encoder: m_t is part of s_t for every row.
15. adaptive n-step returns — :class:`~lirl.learners.lirl.mspl.AdaptiveNStep`, SAC's ``target_fn``.
16. update Q_θ1, Q_θ2, V_ψ, π_φ, α — :meth:`lirl.learners.sac.SAC.update`, unchanged.
17. update the world model — its ``train_step`` on a
    :class:`~lirl.learners.replay.SequenceSampler` draw taken with the batch, on every
    ``lim.train_every``-th SAC update (:meth:`LIRL.world_model_due`; 1: every update,
    as Algorithm 1 has it).

Each part is switched off by :class:`~lirl.learners.lirl.config.LirlConfig` (``maer``,
``lim``, ``mspl``); with all three off this is SAC, update for update.

The world model is LIM's :class:`~lirl.learners.lirl.lim_world_model.WorldModel`, built from
``RunConfig.lim`` (:class:`~lirl.learners.lirl.config.LIMConfig`); ``mb-i`` is this
class with MAER and MSPL off.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.lirl.config import LirlConfig
from lirl.learners.lirl.lim_imagination import Imagination, imagined_count, sac_policy
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.lirl.maer_memory import AttentionMemory, MemoryBank, MemoryWriter, entry_size
from lirl.learners.lirl.maer_priorities import PrioritizedReplay, info_values
from lirl.learners.lirl.mspl import AdaptiveNStep
from lirl.learners.lirl.state_encoder import compose_encoder
from lirl.learners.observation_encoder import make_encoder
from lirl.learners.replay import (
    Batch,
    ReplayBuffer,
    SequenceSampler,
    UniformSampler,
    concat_batches,
    replay_slots,
)
from lirl.learners.replay_windows import gather_window
from lirl.learners.sac import SAC
from lirl.learners.sac_targets import BOOTSTRAPS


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
        # Its rng is the run's, handed over by make_sampler; its starts are saved with the agent.
        self.imagination = (
            None if world_model is None else Imagination(world_model, np.random.default_rng(0))
        )
        self.env_steps = 0  # τ_update counts env steps
        self.world_model_metrics: dict[str, float] = {}  # of the latest world-model step
        base = make_encoder(observation_space, encoder_config or EncoderConfig())
        self.memory: AttentionMemory | None = None
        self.writer: MemoryWriter | None = None
        if cfg.maer:
            size = entry_size(observation_space, action_dim, cfg.memory_pool)
            bank = MemoryBank(cfg.memory_size, size, device)
            self.memory = AttentionMemory(
                int(base.feature_dim),
                bank,
                cfg.memory_hidden,
                cfg.memory_embed,
                cfg.memory_read_dim,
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

    @property
    def batch_size(self) -> int:
        return self.sac.batch_size

    # -- acting (line 6) -------------------------------------------------------------------
    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray:
        return self.sac.act(obs, deterministic)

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
        self.env_steps += len(written)
        efficiency = info_values(infos, "coverage_rate", done, 0.0)
        if self.priorities is not None:
            self.priorities.record(written, efficiency)
        if self.mspl is not None:
            self.mspl.forget(written)
        if self.writer is not None:
            collided = info_values(infos, "collided", done, 0.0)
            self.writer.observe(obs, action, np.asarray(reward), efficiency, collided)

    def make_sampler(self, rng: np.random.Generator) -> LirlSampler:
        if self.imagination is not None:
            self.imagination.rng = rng
        return LirlSampler(self, rng)

    # -- learning (lines 15–17) ------------------------------------------------------------
    def world_model_due(self) -> bool:
        """Whether the next update trains the world model: every ``lim.train_every``-th.

        Counted by SAC's own update count, which a checkpoint saves, so a resumed
        run trains the world model on the updates it would have.
        """
        model = self.world_model
        return model is not None and self.sac.updates % model.config.train_every == 0

    def update(self, batch: Batch) -> dict[str, float]:
        """SAC's update with MSPL's target; then a world-model step if the batch brought
        its sequences (the sampler draws them when :meth:`world_model_due`).

        The ``wm/*`` metrics are the latest world-model step's, so a log that samples
        every N-th update shows them whichever updates train the world model."""
        metrics = self.sac.update(batch, self.mspl)
        if self.mspl is not None:
            metrics.update(self.mspl.stats)
        if self.world_model is not None and batch.sequences is not None:
            self.world_model_metrics = self.world_model.train_step(batch.sequences)
        metrics.update(self.world_model_metrics)
        return metrics

    # -- state -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {"sac": self.sac.state_dict(), "env_steps": self.env_steps}
        if self.priorities is not None:
            state["priorities"] = self.priorities.state_dict()
        if self.writer is not None:
            state["memory"] = self.writer.state_dict()
        if self.mspl is not None:
            state["uncertainty"] = torch.from_numpy(self.mspl.uncertainty.copy())
        if self.world_model is not None and self.imagination is not None:
            state["world_model"] = self.world_model.state_dict()
            state["imagination"] = self.imagination.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sac.load_state_dict(state["sac"])
        self.env_steps = int(state["env_steps"])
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
        if self.world_model is not None and self.imagination is not None:
            self.world_model.load_state_dict(state["world_model"])
            self.imagination.load_state_dict(state["imagination"])


class LirlSampler:
    """Algorithm 1, lines 12–13: the real rows (MAER or uniform) with windows, then imagined."""

    def __init__(self, agent: LIRL, rng: np.random.Generator) -> None:
        self.agent, self.rng = agent, rng
        self.uniform = UniformSampler(rng)
        self.sequences = SequenceSampler(rng)

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch:
        agent, imagination = self.agent, self.agent.imagination
        share = 0.0 if imagination is None else imagination.config.imagined_share
        if agent.world_model is not None and not agent.world_model.imagining:
            share = 0.0  # lim.gate: the model does not yet beat the warp
        real = batch_size - imagined_count(batch_size, share)
        weight = None
        if agent.priorities is not None:
            env, slot, weight = agent.priorities.sample(buffer, real, self.rng, device)
        else:
            env, slot = self.uniform.indices(buffer, real)
        batch = buffer.gather(env, slot, device)
        batch.weight = weight
        if agent.mspl is not None:
            batch.window = gather_window(buffer, env, slot, agent.config.horizon, device)
        if imagination is None:
            return batch
        lim = imagination.config
        if real < batch_size:
            imagined = imagination.draw(
                sac_policy(agent.sac),
                batch_size - real,
                agent.env_steps,
                lambda: self.uniform.sample(buffer, lim.start_pool, device).obs,
            )
            batch = concat_batches(batch, imagined)
        if agent.world_model_due():
            batch.sequences = self.sequences.sample(
                buffer, lim.sequence_batch, lim.sequence_length, device
            )
        return batch
