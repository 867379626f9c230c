"""The variational world model of the latent imagination module, LIM (paper §3.3).

Parts, as §3.3 names them:

- encoder q_φ(z_t | o_t): the CNN + lidar MLP of :mod:`lirl.learners.observation_encoder` (its own
  copy, smaller) and a linear layer to the mean and diagonal σ of a Gaussian;
- dynamics p_θ(z_{t+1} | z_t, a_t): a GRU cell (§3.3 says RNN; §3.1's "Transformer" is
  not taken, see docs/paper-notes.md) whose state h_{t+1} = GRU([z_t; a_t], h_t) gives
  the Gaussian prior of z_{t+1}; h_0 = tanh(W z_0), so a rollout can start from a
  single real observation, as imagination does;
- decoder p_ψ(o_t | z_t): deconvolutions to per-cell Bernoulli logits of the maps,
  and an MLP to the lidar depths (both lie in [0, 1]);
- a reward head and a termination head on [h_{t+1}; z_{t+1}] (the paper is silent; an
  imagined transition needs both), trained on the real transitions.

One :meth:`WorldModel.train_step` on a :class:`~lirl.learners.replay.SequenceBatch`
(o_0..o_L, a/r/done_0..L−1) minimises the negative ELBO of §3.3,

    Σ_t −log p_ψ(o_t | z_t) + β KL(q_φ(z_t | o_t) ‖ p_θ(z_t | z_{t−1}, a_{t−1})),

with z_t ~ q_φ (reparametrised), β = 0.5, and the prior of z_0 a standard normal,
plus the reward (squared error) and termination (cross-entropy) losses.

Interface the agents use (LIRL and ``mb-i``):

- ``train_step(sequences) -> dict[str, float]``;
- ``imagine(obs, policy, horizon, start=None, restart=None) -> Batch``: rollouts of
  ``horizon`` steps from real observations; o_0 is the real observation, o_1.. are
  decoded (maps quantised to uint8, as the buffer holds them), rewards and
  ``terminated`` come from the heads; after a predicted termination a row starts
  afresh from ``restart`` (or, without one, its later steps are dropped), and every
  imagined row has ``env_index == slot == -1`` (:data:`IMAGINED`);
- ``uncertainty(obs) -> Tensor (B,)``: the posterior's mean variance, one scalar per
  observation — the "uncertainty estimate from the world model" §3.1 puts in the state
  (a prior–posterior KL would need the previous step, which a replay sample lacks);
- ``posterior(obs)``: q_φ(z | o), whose mean is the z_t of s_t = [o_t; m_t; z_t] (§3.5).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Normal, kl_divergence
from torch.nn import functional as F

from lirl.learners.divergence import raise_if_diverged
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.networks import mlp
from lirl.learners.observation_encoder import MapLidarEncoder, Observation, make_encoder
from lirl.learners.replay import Batch, SequenceBatch

IMAGINED = -1  # env_index and slot of an imagined transition: it lives in no replay slot
Policy = Callable[[Observation], torch.Tensor]  # observations → actions in [−1, 1]
# count → that many fresh starts: real observations o_0 and their z_0
Restart = Callable[[int], tuple[dict[str, torch.Tensor], torch.Tensor]]


class MapLidarDecoder(nn.Module):
    """z → logits of the maps (three stride-2 deconvolutions from side/8) and the lidar."""

    def __init__(
        self, latent_dim: int, map_shape: tuple[int, int, int], lidar_size: int, channels: int
    ) -> None:
        super().__init__()
        out_channels, side, _ = map_shape
        if side % 8:
            raise ValueError(
                f"the world model's decoder needs a map side divisible by 8, got {side}"
            )
        self.start = (4 * channels, side // 8, side // 8)
        self.project = nn.Linear(latent_dim, 4 * channels * (side // 8) ** 2)
        self.deconv = nn.Sequential(
            nn.ConvTranspose2d(4 * channels, 2 * channels, 4, stride=2, padding=1),
            nn.ReLU(inplace=True),  # as in the encoder's CNN (lirl.learners.observation_encoder)
            nn.ConvTranspose2d(2 * channels, channels, 4, stride=2, padding=1),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(channels, out_channels, 4, stride=2, padding=1),
        )
        # Channels-last sends the deconvolutions to oneDNN: 2× faster forward on CPU (the
        # same outputs; docs/benchmarks.md, "LIRL speed"), and the decoded maps come out in
        # the layout the encoders' convolutions read.
        self.deconv.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        self.lidar = mlp([latent_dim, 64, lidar_size]) if lidar_size else None

    def forward(self, z: torch.Tensor) -> dict[str, torch.Tensor]:
        x = F.relu(self.project(z)).view(-1, *self.start)
        x = x.contiguous(memory_format=torch.channels_last)
        out = {"maps": self.deconv(x)}
        if self.lidar is not None:
            out["lidar"] = self.lidar(z)
        return out


class _Networks(nn.Module):
    def __init__(self, space: gym.spaces.Dict, action_dim: int, config: LIMConfig) -> None:
        super().__init__()
        encoder = make_encoder(space, config.encoder_config())
        if not isinstance(encoder, MapLidarEncoder):
            raise ValueError("the world model needs map observations (a Dict with 'maps')")
        maps = space.spaces["maps"].shape
        lidar = space.spaces.get("lidar")
        assert maps is not None
        lidar_size = int(np.prod(lidar.shape)) if lidar is not None and lidar.shape else 0
        z, h = config.latent_dim, config.hidden_dim
        self.encoder = encoder
        self.posterior = nn.Linear(encoder.feature_dim, 2 * z)
        self.initial_state = nn.Linear(z, h)
        self.cell_input = nn.Sequential(nn.Linear(z + action_dim, h), nn.ELU())
        self.cell = nn.GRUCell(h, h)
        self.prior = nn.Linear(h, 2 * z)
        self.decoder = MapLidarDecoder(
            z, (int(maps[0]), int(maps[1]), int(maps[2])), lidar_size, config.decoder_channels
        )
        self.reward = mlp([h + z, h, 1])
        self.termination = mlp([h + z, h, 1])


class WorldModel:
    """Networks, optimiser and training step of the LIM world model; see the module doc."""

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        config: LIMConfig | None = None,
        device: str | torch.device = "cpu",
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Dict):
            raise ValueError(
                f"the world model needs a Dict observation space, got {observation_space}"
            )
        self.config = config or LIMConfig()
        self.device = torch.device(device)
        self.action_dim = action_dim
        self.nets = _Networks(observation_space, action_dim, self.config).to(self.device)
        self.optimizer = torch.optim.Adam(
            self.nets.parameters(), lr=self.config.learning_rate, fused=True
        )
        self.updates = 0

    # -- distributions ---------------------------------------------------------------------
    def _gaussian(self, params: torch.Tensor) -> Normal:
        mean, raw = params.chunk(2, dim=-1)
        return Normal(mean, F.softplus(raw) + self.config.min_std)

    def posterior(self, obs: Observation) -> Normal:
        """q_φ(z | o) for a batch of observations."""
        return self._gaussian(self.nets.posterior(self.nets.encoder(obs)))

    def initial_state(self, z: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.nets.initial_state(z))

    def transition(
        self, z: torch.Tensor, action: torch.Tensor, h: torch.Tensor
    ) -> tuple[torch.Tensor, Normal]:
        """h_{t+1} = GRU([z_t; a_t], h_t) and the prior p_θ(z_{t+1} | z_t, a_t)."""
        h = self.nets.cell(self.nets.cell_input(torch.cat([z, action], dim=-1)), h)
        return h, self._gaussian(self.nets.prior(h))

    def heads(self, h: torch.Tensor, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Predicted reward and termination logit of the transition that led to (h, z)."""
        x = torch.cat([h, z], dim=-1)
        return self.nets.reward(x).squeeze(-1), self.nets.termination(x).squeeze(-1)

    def decode(self, z: torch.Tensor) -> dict[str, torch.Tensor]:
        """E[o | z] with o in [0, 1] per map cell and lidar beam."""
        return {k: torch.sigmoid(v) for k, v in self.nets.decoder(z).items()}

    @staticmethod
    def to_observation(mean: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """The decoded mean in the agent's observation format: maps as uint8 bytes."""
        out = dict(mean)
        out["maps"] = mean["maps"].mul(255.0).round_().to(torch.uint8)
        return out

    # -- learning --------------------------------------------------------------------------
    def losses(self, seq: SequenceBatch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The negative ELBO (per observation) and head losses of one sequence batch."""
        assert isinstance(seq.obs, dict)
        cfg = self.config
        batch, length = seq.action.shape[:2]
        flat = {k: v.flatten(0, 1) for k, v in seq.obs.items()}  # (B·(L+1), ...)
        post = self.posterior(flat)
        z_flat = post.rsample()
        z = z_flat.view(batch, length + 1, -1)
        post_mean = post.mean.view(batch, length + 1, -1)
        post_std = post.stddev.view(batch, length + 1, -1)
        # z_0 has no predecessor: its prior is N(0, I).
        first = Normal(post_mean[:, 0], post_std[:, 0])
        standard = Normal(torch.zeros_like(first.mean), torch.ones_like(first.mean))
        kls = [kl_divergence(first, standard).sum(-1)]
        rewards, done_logits = [], []
        h = self.initial_state(z[:, 0])
        for t in range(length):
            h, prior = self.transition(z[:, t], seq.action[:, t], h)
            target = Normal(post_mean[:, t + 1], post_std[:, t + 1])
            kls.append(kl_divergence(target, prior).sum(-1))
            r, d = self.heads(h, z[:, t + 1])
            rewards.append(r)
            done_logits.append(d)
        logits = self.nets.decoder(z_flat)
        recon = sum(
            F.binary_cross_entropy_with_logits(
                logits[k], flat[k].float().mul(1.0 / 255.0) if k == "maps" else flat[k].float(),
                reduction="none",
            ).flatten(1).sum(1)
            for k in logits
        )  # fmt: skip
        assert isinstance(recon, torch.Tensor)
        kl = torch.stack(kls, dim=1).mean()
        reward_loss = 0.5 * (torch.stack(rewards, dim=1) - seq.reward).pow(2).mean()
        done_loss = F.binary_cross_entropy_with_logits(
            torch.stack(done_logits, dim=1), seq.terminated
        )
        neg_elbo = recon.mean() + cfg.beta_kl * kl
        parts = {
            "wm/neg_elbo": neg_elbo.detach(),
            "wm/recon": recon.mean().detach(),
            "wm/kl": kl.detach(),
            "wm/reward": reward_loss.detach(),
            "wm/termination": done_loss.detach(),
        }
        return neg_elbo + reward_loss + done_loss, parts

    def train_step(self, sequences: SequenceBatch) -> dict[str, float]:
        """One Adam step on real sequences from the replay; raises before a NaN step."""
        total, parts = self.losses(sequences)
        raise_if_diverged(total, "world model", self.updates)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        nn.utils.clip_grad_norm_(self.nets.parameters(), self.config.grad_clip)
        self.optimizer.step()
        self.updates += 1
        keys = list(parts)
        values = torch.stack([parts[k].float() for k in keys]).tolist()
        return dict(zip(keys, values, strict=True))

    # -- prediction and imagination --------------------------------------------------------
    @torch.no_grad()
    def uncertainty(self, obs: Observation) -> torch.Tensor:
        """Mean posterior variance per observation, shape (B,)."""
        return self.posterior(obs).variance.mean(-1)

    @torch.no_grad()
    def predict(self, obs: Observation, actions: torch.Tensor) -> list[dict[str, torch.Tensor]]:
        """Open-loop E[o_1..o_L] from o_0 and a_0..a_{L−1} (B, L, A), through the means.

        What the figures score against repeat-the-last-frame: no posterior after o_0.
        """
        z = self.posterior(obs).mean
        h = self.initial_state(z)
        out = []
        for t in range(actions.shape[1]):
            h, prior = self.transition(z, actions[:, t], h)
            z = prior.mean
            out.append(self.decode(z))
        return out

    @torch.no_grad()
    def imagine(
        self,
        obs: Observation,
        policy: Policy,
        horizon: int,
        start: torch.Tensor | None = None,
        restart: Restart | None = None,
    ) -> Batch:
        """Imagined transitions from real ``obs``, acting with ``policy`` (module doc).

        ``start`` is z_0 when the caller holds latents refreshed every τ_update steps
        (:class:`lirl.learners.lirl.lim_imagination.Imagination`); otherwise z_0 ~ q_φ(z | obs).
        With ``restart``, a row predicted terminal begins a new rollout from a fresh
        start at its next step (as a vector env resets), so all B · ``horizon`` steps
        are transitions of one batched rollout; without it, its later steps are dropped.
        """
        assert isinstance(obs, dict)
        z = self.posterior(obs).sample() if start is None else start
        h = self.initial_state(z)
        current: dict[str, torch.Tensor] = dict(obs)
        alive = torch.ones(z.shape[0], dtype=torch.bool, device=z.device)
        steps: dict[str, list[Any]] = {k: [] for k in ("obs", "a", "r", "next", "done", "keep")}
        for step in range(horizon):
            action = policy(current)
            h, prior = self.transition(z, action, h)
            z = prior.sample()
            reward, done_logit = self.heads(h, z)
            nxt = self.to_observation(self.decode(z))
            done = done_logit > 0
            for key, value in zip(steps, (current, action, reward, nxt, done, alive), strict=True):
                steps[key].append(value)
            current = nxt
            if restart is None:
                alive = alive & ~done
            elif step + 1 < horizon and bool(done.any()):
                fresh_obs, fresh_z = restart(int(done.sum()))
                current = {k: v.index_put((done,), fresh_obs[k]) for k, v in nxt.items()}
                z = z.index_put((done,), fresh_z)
                h = h.index_put((done,), self.initial_state(fresh_z))
        keep = torch.cat(steps["keep"])

        def rows(key: str) -> torch.Tensor:
            return torch.cat(steps[key])[keep]

        def observations(key: str) -> dict[str, torch.Tensor]:
            return {k: torch.cat([o[k] for o in steps[key]])[keep] for k in obs}

        marker = np.full(int(keep.sum()), IMAGINED, dtype=np.int64)
        return Batch(
            obs=observations("obs"),
            action=rows("a"),
            reward=rows("r"),
            next_obs=observations("next"),
            terminated=rows("done").float(),
            env_index=marker,
            slot=marker.copy(),
        )

    # -- state -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "networks": self.nets.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.nets.load_state_dict(state["networks"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])
