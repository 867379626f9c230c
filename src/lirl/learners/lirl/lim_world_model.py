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

With ``lim.prior = "kinematic"`` (ours, issue 21 §1) the maps of o_{t+1} are predicted
from o_t's maps moved by a_t (:func:`lirl.world.egocentric_warp.warp_maps`, which needs
the run's :class:`~lirl.world.config.EnvConfig`, ``world=``) and the decoder gives only
the residual logits on top (:func:`residual_logits`); its last deconvolution starts at
zero, so an untrained model predicts the warp itself. With ``lim.reward = "swept"`` too,
every predicted reward is R_area of the area the warp paints plus the reward head, which
is trained on the rest (r minus that R_area of the real o_t and a_t); ``lim.contacts``
stops the warp where the obstacles in o_t stop the robot, and charges the collision
penalty there in that reward. The warp reads the previous
observation: the real o_t in :meth:`WorldModel.losses` (teacher forcing), the previous
prediction, quantised to uint8 as the buffer holds it, in :meth:`WorldModel.predict`
and :meth:`WorldModel.imagine`. o_0's maps, with no predecessor, are not reconstructed
(:meth:`WorldModel._kinematic_reconstruction` says why); the lidar is decoded as in the
plain LIM; the latent dynamics, the heads and the uncertainty are unchanged.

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
from typing import Any, NamedTuple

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
from lirl.world.config import EnvConfig
from lirl.world.egocentric_warp import cells_per_pixel, contact_pose_change, warp_maps

IMAGINED = -1  # env_index and slot of an imagined transition: it lives in no replay slot
Policy = Callable[[Observation], torch.Tensor]  # observations → actions in [−1, 1]
# count → that many fresh starts: real observations o_0 and their z_0
Restart = Callable[[int], tuple[dict[str, torch.Tensor], torch.Tensor]]
GATE_DECAY = 0.9
"""Weight of the past in the running one-step errors that ``lim.gate`` compares: about the
last ten world-model steps."""
GATE_MARGIN = 0.99
"""``lim.gate`` opens when the model's error is below this share of the warp's: a win by
1 %, so that an untrained residual, which ties the warp up to float rounding, does not."""
PRIOR_EPSILON = 1e-3
"""ε of :func:`residual_logits`: the warp's fractions are clipped to [ε, 1 − ε] before the
logit. Below half a uint8 step (1/510), so a zero residual gives back every warped byte."""


class Warp(NamedTuple):
    """The kinematic prior of a step: o_t's maps moved by a_t (uint8), and its reward:
    R_area of the area its painting newly covers
    (:meth:`lirl.world.config.EnvConfig.area_reward`), minus the collision penalty where
    ``lim.contacts`` found the known obstacles stop the robot; None unless
    ``lim.reward = "swept"`` reads it."""

    maps: torch.Tensor
    reward: torch.Tensor | None


def residual_logits(moved: torch.Tensor, residual: torch.Tensor) -> torch.Tensor:
    """Map logits of o_{t+1}: logit(clip(warp / 255, ε, 1 − ε)) + the decoder's residual.

    Why a residual: the maps are egocentric, so most of o_{t+1} is o_t moved by the
    robot's own step, which ``moved`` (the warp of o_t by a_t, uint8) already holds; the
    decoder is left to learn what the motion does not explain — what the lidar newly
    sees, the window's edges, a collision that stopped the robot. Adding in logit space
    keeps the prediction a Bernoulli mean in (0, 1) whatever the residual, and a zero
    residual is the warp itself. The clip keeps the warp's many 0s and 255s finite
    (±6.9 logits), so a wrong prior cell costs a bounded correction.
    """
    prior = moved.float().mul(1.0 / 255.0).clamp_(PRIOR_EPSILON, 1.0 - PRIOR_EPSILON)
    return torch.logit(prior) + residual


def _unit(key: str, values: torch.Tensor) -> torch.Tensor:
    """An observation part as the decoder's Bernoulli targets in [0, 1] (maps are bytes)."""
    return values.float().mul(1.0 / 255.0) if key == "maps" else values.float()


def _bernoulli_nll(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """−log p(target | logits) summed per observation (first axis)."""
    per_cell = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    return per_cell.flatten(1).sum(1)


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
        *,
        world: EnvConfig | None = None,
    ) -> None:
        """``world`` is the coverage world whose motion the kinematic prior warps by;
        needed with ``config.prior == "kinematic"``, unused otherwise."""
        if not isinstance(observation_space, gym.spaces.Dict):
            raise ValueError(
                f"the world model needs a Dict observation space, got {observation_space}"
            )
        self.config = config or LIMConfig()
        self.device = torch.device(device)
        self.action_dim = action_dim
        self.nets = _Networks(observation_space, action_dim, self.config).to(self.device)
        self.world: EnvConfig | None = None  # set: o_{t+1}'s maps are the warp's residual
        self.cells: int | None = None  # the world's pixel_cells, which the warp moves by
        if self.config.prior == "kinematic":
            self._use_kinematic_prior(observation_space, world)
        # lim.gate: the world the warp-only reference moves by, and the running one-step
        # map errors (model, warp) on real sequences before each step on them.
        self.reference: EnvConfig | None = None
        self.one_step_errors: tuple[float, float] | None = None
        if self.config.gate:
            if world is None:
                raise ValueError(
                    "lim.gate compares the model with the kinematic warp: "
                    "pass the coverage world (WorldModel(..., world=env_config))"
                )
            self.reference, self.cells = world, cells_per_pixel(world)
        self.optimizer = torch.optim.Adam(
            self.nets.parameters(), lr=self.config.learning_rate, fused=True
        )
        self.updates = 0

    def _use_kinematic_prior(self, space: gym.spaces.Dict, world: EnvConfig | None) -> None:
        """Check ``world`` against the maps and zero the decoder's last deconvolution, so
        that an untrained model predicts the warp itself (:func:`residual_logits`)."""
        if world is None:
            raise ValueError(
                "lim.prior='kinematic' warps the maps by the robot's motion: "
                "pass the coverage world (WorldModel(..., world=env_config))"
            )
        obs = world.observation
        expected = (obs.scales * 3, obs.size, obs.size)
        maps = space.spaces["maps"].shape
        if maps != expected:
            raise ValueError(
                f"lim.prior='kinematic': the world's maps are {expected}, "
                f"the observation space's {maps}"
            )
        self.world, self.cells = world, cells_per_pixel(world)
        last = self.nets.decoder.deconv[-1]
        assert isinstance(last, nn.ConvTranspose2d)
        with torch.no_grad():
            last.weight.zero_()
            if last.bias is not None:
                last.bias.zero_()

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

    def decode(self, z: torch.Tensor, moved: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """E[o | z] with o in [0, 1] per map cell and lidar beam; with ``moved`` (the warp
        of the previous maps, uint8) the maps' logits are the residual on it."""
        logits = self.nets.decoder(z)
        if moved is not None:
            logits["maps"] = residual_logits(moved, logits["maps"])
        return {k: torch.sigmoid(v) for k, v in logits.items()}

    def warp(self, maps: torch.Tensor, action: torch.Tensor) -> Warp | None:
        """The kinematic prior of the next maps: uint8 ``maps`` (N, C, H, W) moved by
        ``action`` (N, 2), and (with ``lim.reward = "swept"``) the reward read off it, on
        the maps' device; None without the prior."""
        world = self.world
        if world is None:
            return None
        observed, actions = maps.cpu().numpy(), action.detach().cpu().numpy()
        change, collided = None, None
        if self.config.contacts:
            change, collided = contact_pose_change(observed, actions, world, cells=self.cells)
        # The swept area only where a reward is read off the warp.
        area = np.empty(maps.shape[0]) if self.config.reward == "swept" else None
        moved = warp_maps(
            observed, actions, world, cells=self.cells, pose_change=change, swept_area=area
        )
        if area is None:
            return Warp(torch.from_numpy(moved).to(maps.device), None)
        reward = world.area_reward(area)
        if collided is not None:
            reward = reward - world.reward.collision_penalty * collided
        return Warp(
            torch.from_numpy(moved).to(maps.device),
            torch.from_numpy(reward).float().to(maps.device),
        )

    def reward(self, head: torch.Tensor, warp: Warp | None) -> torch.Tensor:
        """The predicted reward of a step: the head's, plus the warp's where
        ``lim.reward = "swept"``."""
        if self.config.reward == "swept":
            assert warp is not None and warp.reward is not None  # the config requires the prior
            return head + warp.reward
        return head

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
        # The warp of every real o_t by a_t (t < L), the prior of o_{t+1}.
        warp = self.warp(seq.obs["maps"][:, :length].flatten(0, 1), seq.action.flatten(0, 1))
        if warp is None:
            recon = sum(_bernoulli_nll(logits[k], _unit(k, flat[k])) for k in logits)
        else:  # o_1..o_L's maps: the residual on the warp of the real o_{t−1} by a_{t−1}
            recon = self._kinematic_reconstruction(logits, flat, seq, warp.maps)
        assert isinstance(recon, torch.Tensor)
        kl = torch.stack(kls, dim=1).mean()
        predicted = self.reward(torch.stack(rewards, dim=1).flatten(), warp).view(batch, length)
        reward_loss = 0.5 * (predicted - seq.reward).pow(2).mean()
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

    def _kinematic_reconstruction(
        self,
        logits: dict[str, torch.Tensor],
        flat: dict[str, torch.Tensor],
        seq: SequenceBatch,
        moved: torch.Tensor,
    ) -> torch.Tensor:
        """−log p(o_t | z_t) per observation (B·(L+1),) under the kinematic prior.

        The maps of o_1..o_L are the residual on the warp of the real o_{t−1} by a_{t−1}
        (teacher forcing); o_0's maps, which have no warp, are left out: fitting them
        with the same decoder teaches it whole maps, which it then adds to every warp
        (benchmarks/warp_prediction_error.py after 150 updates: one-step map error 0.0043
        with them, 0.0030 without, 0.0030 for the bare warp). Nothing decodes o_0:
        prediction and imagination start from the real one. The lidar of every o_t is
        decoded as in the plain LIM.
        """
        assert isinstance(seq.obs, dict)
        batch, length = seq.action.shape[:2]
        maps = seq.obs["maps"]
        decoded = logits["maps"].unflatten(0, (batch, length + 1))[:, 1:].flatten(0, 1)
        composed = residual_logits(moved, decoded)
        per_map = _bernoulli_nll(composed, _unit("maps", maps[:, 1:].flatten(0, 1)))
        recon = F.pad(per_map.view(batch, length), (1, 0)).flatten()
        for key in (k for k in logits if k != "maps"):
            recon = recon + _bernoulli_nll(logits[key], _unit(key, flat[key]))
        return recon

    @property
    def imagining(self) -> bool:
        """Whether imagined rows enter the batches: always, or with ``lim.gate`` while the
        model's running one-step error is below the warp's (by :data:`GATE_MARGIN`)."""
        if not self.config.gate:
            return True
        errors = self.one_step_errors
        return errors is not None and errors[0] < GATE_MARGIN * errors[1]

    @torch.no_grad()
    def _score_one_step(self, seq: SequenceBatch) -> dict[str, torch.Tensor]:
        """Update the running one-step map errors of the model and of the warp alone on
        ``seq``, which the model has not yet stepped on (``lim.gate``). The warp alone is
        the model's own prior without its residual (with its contacts, if on; clipped to
        [ε, 1 − ε] as :func:`residual_logits` clips it, so an untrained residual ties it
        exactly); for the plain LIM, the warp from the actions, clipped alike."""
        assert isinstance(seq.obs, dict) and self.reference is not None
        first = {k: v[:, 0] for k, v in seq.obs.items()}
        z = self.posterior(first).mean
        predicted, prior, _, _ = self._predict_step(
            z, self.initial_state(z), first["maps"], seq.action[:, 0]
        )
        real = _unit("maps", seq.obs["maps"][:, 1])
        if prior is None:
            moved = warp_maps(
                first["maps"].cpu().numpy(),
                seq.action[:, 0].cpu().numpy(),
                self.reference,
                cells=self.cells,
            )
            alone = torch.from_numpy(moved).to(real.device)
        else:
            alone = prior.maps
        alone_mean = _unit("maps", alone).clamp_(PRIOR_EPSILON, 1.0 - PRIOR_EPSILON)
        now = ((predicted["maps"] - real).pow(2).mean(), (alone_mean - real).pow(2).mean())
        model, reference = (float(e) for e in now)
        if self.one_step_errors is not None:
            past_model, past_reference = self.one_step_errors
            model = GATE_DECAY * past_model + (1.0 - GATE_DECAY) * model
            reference = GATE_DECAY * past_reference + (1.0 - GATE_DECAY) * reference
        self.one_step_errors = (model, reference)
        return {
            "wm/one_step_error": torch.tensor(model),
            "wm/warp_error": torch.tensor(reference),
            "wm/imagining": torch.tensor(float(self.imagining)),
        }

    def train_step(self, sequences: SequenceBatch) -> dict[str, float]:
        """One Adam step on real sequences from the replay; raises before a NaN step.
        With ``lim.gate`` the sequences first score the model against the warp."""
        scores = self._score_one_step(sequences) if self.config.gate else {}
        total, parts = self.losses(sequences)
        parts.update(scores)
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
        """Open-loop E[o_1..o_L] from o_0 and a_0..a_{L−1} (B, L, A), through the means,
        each step's dict with the predicted r_t under ``"reward"`` (B,).

        What the figures score against repeat-the-last-frame: no posterior after o_0.
        With the kinematic prior each step's maps are the residual on the warp of the
        previous step's (o_0's, then the predictions quantised to uint8).
        """
        assert isinstance(obs, dict)
        z = self.posterior(obs).mean
        h = self.initial_state(z)
        maps = obs["maps"]
        out = []
        for t in range(actions.shape[1]):
            decoded, _, z, h = self._predict_step(z, h, maps, actions[:, t])
            maps = self.to_observation(decoded)["maps"]
            out.append(decoded)
        return out

    def _predict_step(
        self, z: torch.Tensor, h: torch.Tensor, maps: torch.Tensor, action: torch.Tensor
    ) -> tuple[dict[str, torch.Tensor], Warp | None, torch.Tensor, torch.Tensor]:
        """One step of :meth:`predict` from (z, h) and the maps it holds: the decoded mean
        with its ``"reward"``, the warp it started from, and the next (z, h)."""
        warp = self.warp(maps, action)
        h, prior = self.transition(z, action, h)
        z = prior.mean
        decoded = self.decode(z, None if warp is None else warp.maps)
        return {**decoded, "reward": self.reward(self.heads(h, z)[0], warp)}, warp, z, h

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
            warp = self.warp(current["maps"], action)
            h, prior = self.transition(z, action, h)
            z = prior.sample()
            head, done_logit = self.heads(h, z)
            reward = self.reward(head, warp)
            nxt = self.to_observation(self.decode(z, None if warp is None else warp.maps))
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
            "one_step_errors": self.one_step_errors,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.nets.load_state_dict(state["networks"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])
        errors = state.get("one_step_errors")  # absent from checkpoints before lim.gate
        self.one_step_errors = None if errors is None else (float(errors[0]), float(errors[1]))
