"""Imagined experience for the SAC batch (paper §3.3; Algorithm 1, line 13).

1. Every τ_update = 10 env steps, :meth:`Imagination.maybe_refresh` takes fresh real
   observations (the training loop passes a replay sample) and stores them with
   their posterior q_φ(z_0 | o); between refreshes imagination starts from these
   latents, so imagined experience stays grounded in recent real states (§3.3).
2. :meth:`Imagination.transitions` rolls ⌈n / T⌉ trajectories of T = 5 steps from
   randomly drawn starts with the current policy, acting on decoded observations
   (the policy is the agent's own, observation in, action out), and keeps ``n``.
   A trajectory the termination head ends is followed, in the same row of the same
   batched rollout, by a new one from a fresh start, so one rollout always yields
   ⌈n / T⌉ · T ≥ n transitions (re-rolling the rows a termination cut took up to
   five rollouts of a few rows each with an untrained head; docs/benchmarks.md).
3. :meth:`Imagination.draw` keeps them in a small model buffer, as MBPO does (Janner
   et al. 2019; the paper's D "containing both real and imagined experiences", §3.5):
   one rollout yields ``lim.rollout_every`` batches' worth, shuffled, and each batch
   takes the next n of them, so every imagined transition is used once and a batch's
   were rolled by a policy at most ``rollout_every`` − 1 updates old. Starts are
   refreshed (step 1) when a rollout is due, so each rollout starts from latents at
   most τ_update env steps old. With ``rollout_every`` = 1 every batch rolls afresh.
4. The agent's sampler (:class:`~lirl.learners.lirl.agent.LirlSampler`) draws B − n real
   rows and appends n = :func:`imagined_count` (B, γ_im) = round(γ_im · B) imagined ones
   (γ_im = 0.3).

Imagined rows carry ``env_index == slot == -1``: a prioritised replay must not
update priorities for them, and a multi-step return estimator has no stored
successors to read for them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_world_model import IMAGINED, Policy, WorldModel
from lirl.learners.observation_encoder import Observation
from lirl.learners.replay import Batch, concat_batches
from lirl.learners.sac import SAC


def imagined_count(batch_size: int, share: float) -> int:
    """Rows of a ``batch_size`` batch that are imagined: the nearest integer to share · B."""
    if not 0.0 <= share < 1.0:
        raise ValueError(f"imagined share must lie in [0, 1), got {share}")
    return math.floor(share * batch_size + 0.5)


def _rows(batch: Batch, n: int | slice | torch.Tensor) -> Batch:
    """The first ``n`` rows of ``batch``, or the rows a slice or index tensor picks."""
    pick = slice(n) if isinstance(n, int) else n
    at = pick if isinstance(pick, slice) else pick.numpy()

    def cut(obs: Observation) -> Observation:
        return {k: v[pick] for k, v in obs.items()} if isinstance(obs, dict) else obs[pick]

    return Batch(
        obs=cut(batch.obs),
        action=batch.action[pick],
        reward=batch.reward[pick],
        next_obs=cut(batch.next_obs),
        terminated=batch.terminated[pick],
        env_index=batch.env_index[at],
        slot=batch.slot[at],
        weight=None if batch.weight is None else batch.weight[pick],
        discount=None if batch.discount is None else batch.discount[pick],
    )


def is_imagined(batch: Batch) -> np.ndarray:
    """Which rows of a (mixed) batch came from the world model."""
    return np.asarray(batch.env_index == IMAGINED)


def sac_policy(agent: SAC) -> Policy:
    """The agent's current stochastic policy on tensor observations (what imagination acts with)."""

    def act(obs: Observation) -> torch.Tensor:
        action, _ = agent.actor(agent.encoder(obs))
        return action

    return act


class Imagination:
    """The starting latents of imagination and their τ_update refresh (module doc, 1–2).

    ``rng`` picks the starts: pass the run's generator, whose state a checkpoint saves,
    and :meth:`state_dict` holds the rest, so a resumed run imagines what it would have.
    """

    def __init__(
        self, world_model: WorldModel, rng: np.random.Generator, config: LIMConfig | None = None
    ) -> None:
        self.world_model = world_model
        self.config = config or world_model.config
        self.rng = rng
        self.start_obs: dict[str, torch.Tensor] | None = None
        self.start_mean: torch.Tensor | None = None
        self.start_std: torch.Tensor | None = None
        self.refreshed_at: int | None = None  # env step of the last refresh
        self.pool: Batch | None = None  # the model buffer: rolled, not yet used (module doc, 3)

    def due(self, env_step: int) -> bool:
        last = self.refreshed_at
        return last is None or env_step - last >= self.config.refresh_every

    @torch.no_grad()
    def refresh(self, obs: Observation, env_step: int) -> None:
        """Encode real observations as the new starting latents z_0."""
        if not isinstance(obs, dict):
            raise ValueError("imagination starts from map observations (a dict)")
        posterior = self.world_model.posterior(obs)
        self.start_obs = dict(obs)
        self.start_mean, self.start_std = posterior.mean, posterior.stddev
        self.refreshed_at = env_step

    def maybe_refresh(self, env_step: int, real_obs: Callable[[], Observation]) -> bool:
        """Refresh from ``real_obs()`` (called only when due) every τ_update env steps.

        The loop passes e.g. ``lambda: sampler.sample(buffer, cfg.start_pool, device).obs``.
        """
        if not self.due(env_step):
            return False
        self.refresh(real_obs(), env_step)
        return True

    def starts(self, count: int) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """``count`` starts drawn from the refreshed pool: o_0 and z_0 ~ q_φ(z | o_0)."""
        if self.start_obs is None or self.start_mean is None or self.start_std is None:
            raise RuntimeError("imagination has no starting latents: call refresh first")
        pick = torch.from_numpy(self.rng.integers(0, len(self.start_mean), size=count))
        z0 = torch.normal(self.start_mean[pick], self.start_std[pick])
        return {k: v[pick] for k, v in self.start_obs.items()}, z0

    @torch.no_grad()
    def transitions(self, policy: Policy, n: int) -> Batch:
        """Exactly ``n`` imagined transitions from one batched rollout of ⌈n / T⌉ starts."""
        horizon = self.config.horizon
        obs, z0 = self.starts(max(1, math.ceil(n / horizon)))  # n = 0: a batch needs its keys
        rollout = self.world_model.imagine(obs, policy, horizon, start=z0, restart=self.starts)
        return _rows(rollout, n)

    def draw(
        self, policy: Policy, n: int, env_step: int, real_obs: Callable[[], Observation]
    ) -> Batch:
        """``n`` imagined transitions from the model buffer, which one rollout of
        ``rollout_every`` · n (from starts refreshed if due) refills when it runs short."""
        pool = self.pool
        if pool is None or len(pool) < n:
            self.maybe_refresh(env_step, real_obs)
            every = self.config.rollout_every
            fresh = self.transitions(policy, n * every)
            if every > 1:  # a batch takes rows of every depth and trajectory, not one step's
                fresh = _rows(fresh, torch.from_numpy(self.rng.permutation(len(fresh))))
            pool = fresh if pool is None or len(pool) == 0 else concat_batches(pool, fresh)
        self.pool = _rows(pool, slice(n, None))
        return _rows(pool, n)

    # -- state -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "start_obs": self.start_obs,
            "start_mean": self.start_mean,
            "start_std": self.start_std,
            "refreshed_at": self.refreshed_at,
            "pool": None if self.pool is None else _pool_state(self.pool),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.start_obs = state["start_obs"]
        self.start_mean = state["start_mean"]
        self.start_std = state["start_std"]
        self.refreshed_at = state["refreshed_at"]
        pool = state.get("pool")  # absent from checkpoints written before the model buffer
        self.pool = None if pool is None else _pool_from_state(pool)


def _pool_state(pool: Batch) -> dict[str, Any]:
    """The model buffer's tensors (its rows are all imagined: no slots to save), copied:
    they are views into the whole rollout, whose used rows a checkpoint need not hold."""
    parts = {
        "obs": pool.obs,
        "action": pool.action,
        "reward": pool.reward,
        "next_obs": pool.next_obs,
        "terminated": pool.terminated,
    }
    return {
        k: {n: t.clone() for n, t in v.items()} if isinstance(v, dict) else v.clone()
        for k, v in parts.items()
    }


def _pool_from_state(state: dict[str, Any]) -> Batch:
    marker = np.full(len(state["action"]), IMAGINED, dtype=np.int64)
    return Batch(**state, env_index=marker, slot=marker.copy())
