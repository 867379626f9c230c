"""MSPL: adaptive n-step targets for SAC's critic (paper §3.4; Algorithm 1, line 15).

For each real transition of a batch, with its :class:`~lirl.learners.replay_windows.Window`
of the L ≤ K steps that follow it in its own episode (K = 5, §4.2):

1. b̄(s_{t+k}) for k = 1..L with the *target* encoder and the bootstrap b of
   the configured SAC target (:data:`~lirl.learners.sac_targets.BOOTSTRAPS`):
   V in §3.4's formulas is the state value SAC's critic regresses towards, so
   n = 1 gives exactly SAC's one-step target. One encoder pass covers the
   window's distinct observations (:class:`~lirl.learners.replay_windows.Window`), o_{t+1}'s
   features are the ones SAC already computed, and one bootstrap pass covers both.
2. G^(n) = Σ_{k<n} γ^k r_{t+k} + γ^n b̄(s_{t+n}) for n = 1..L (no bootstrap
   after a termination; n > L is not offered: returns stop at episode ends).
3. δ^(n) = G^(n) − b(s_t), V(s_t) the *online* networks' value on the features
   SAC's update computed for o_t (the TD error's usual convention: the current
   estimate of s_t against targets of its successors; and o_t needs no second
   encoder pass — docs/paper-notes.md).
4. U ← (1 − β_U) U + β_U |δ^(1)|, β_U = 0.1, kept per experience (replay slot),
   updated each time it is sampled, reset when its slot is overwritten.
5. n_t = argmin_n |δ^(n)| + λ U (n − 1) — the penalty grows with n (issue 8:
   §3.4's λU(s_t) is the same for every n and could not change the choice);
   the smallest n wins ties. ``fixed_n`` replaces the choice by min(N, L).
6. y = G^(n_t), the critic's target. Imagined rows (after the window's rows)
   have no window and no identity: they get the one-step target.

The mean chosen n and mean U are reported with each update (``mspl/*``).
"""

from __future__ import annotations

import numpy as np
import torch

from lirl.learners.lirl.config import LirlConfig
from lirl.learners.replay_windows import Window
from lirl.learners.sac_targets import Bootstrap, TargetInputs


def n_step_returns(
    reward: torch.Tensor, terminated: torch.Tensor, bootstrap: torch.Tensor, gamma: float
) -> torch.Tensor:
    """G^(n), n = 1..K, shape (B, K), from rewards r_{t..t+K−1}, termination flags and
    b(s_{t+1..t+K}), all (B, K). Entries past an episode's end are meaningless."""
    horizon = reward.shape[1]
    powers = gamma ** torch.arange(horizon + 1, dtype=reward.dtype, device=reward.device)
    discounted = torch.cumsum(reward * powers[:horizon], dim=1)
    alive = torch.cumprod(1.0 - terminated, dim=1)  # no termination within the first n steps
    return discounted + powers[1:] * alive * bootstrap


def select_n(
    delta: torch.Tensor, uncertainty: torch.Tensor, weight: float, length: torch.Tensor
) -> torch.Tensor:
    """argmin_n |δ^(n)| + λ U (n − 1) over n ≤ length, as a 0-based index (B,)."""
    steps = torch.arange(delta.shape[1], device=delta.device)
    score = delta.abs() + weight * uncertainty[:, None] * steps
    score = score.masked_fill(steps[None] >= length[:, None], float("inf"))
    return score.argmin(dim=1)  # first minimum: the shortest n on ties


class AdaptiveNStep:
    """The target function (``SAC.update(batch, target_fn)``) of steps 1–6, with its U."""

    def __init__(self, config: LirlConfig, n_envs: int, slots: int, bootstrap: Bootstrap) -> None:
        self.horizon = config.horizon
        self.rate = config.uncertainty_rate
        self.weight = config.uncertainty_weight
        self.fixed_n = config.fixed_n
        self.bootstrap = bootstrap
        self.uncertainty = np.zeros((n_envs, slots), dtype=np.float32)
        # The latest sampling's chosen n and U, read as floats only by ``stats``: no
        # Python float inside the update, which torch.compile would specialise on.
        self.latest: tuple[torch.Tensor, np.ndarray] | None = None

    @property
    def stats(self) -> dict[str, float]:
        """Mean chosen n and mean U of the latest sampling (``mspl/*`` metrics)."""
        if self.latest is None:
            return {}
        chosen, u = self.latest
        return {
            "mspl/n_mean": float(chosen.float().mean()) + 1.0,
            "mspl/uncertainty_mean": float(np.mean(u)),
        }

    def forget(self, written: np.ndarray) -> None:
        """A new experience in slot ``written[e]`` of each env starts with U = 0."""
        self.uncertainty[np.arange(len(written)), written] = 0.0

    def step_values(self, x: TargetInputs, window: Window) -> torch.Tensor:
        """b̄(s_{t+1}) … b̄(s_{t+K}), (B, K), from one target-encoder pass over the window's
        distinct observations and one bootstrap pass; o_{t+1}'s features are SAC's own
        ``next_features``. Past L each row holds its b̄(s_{t+1}), which no return reads."""
        assert x.target_encoder is not None
        rows = len(window)
        encoded = x.target_encoder(window.obs)
        values = self.bootstrap(x, torch.cat([encoded, x.next_features[:rows]]))
        own_next = len(encoded) + torch.arange(rows, device=values.device)
        index = window.index[:, 1:]
        return values[torch.where(index >= 0, index, own_next[:, None])]

    def state_value(self, x: TargetInputs, rows: int) -> torch.Tensor:
        """V(s_t) of the first ``rows`` rows: the bootstrap on the online networks and
        the online features SAC's update already computed for o_t (step 3)."""
        if x.features is None:
            raise ValueError("MSPL's V(s_t) needs the online features of o_t")
        return self.bootstrap(x.online(), x.features[:rows])

    @torch.no_grad()
    def __call__(self, x: TargetInputs) -> torch.Tensor:
        window = x.batch.window
        if window is None or x.target_encoder is None:
            raise ValueError("MSPL needs the batch's window and the target encoder")
        rows = len(window)
        values = self.step_values(x, window)
        returns = n_step_returns(window.reward, window.terminated, values, x.gamma)
        delta = returns - self.state_value(x, rows)[:, None]
        env, slot = x.batch.env_index[:rows], x.batch.slot[:rows]
        u = (1.0 - self.rate) * self.uncertainty[env, slot] + self.rate * (
            delta[:, 0].abs().cpu().numpy()
        )
        self.uncertainty[env, slot] = u
        if self.fixed_n is None:
            chosen = select_n(
                delta, torch.from_numpy(u).to(delta.device), self.weight, window.length
            )
        else:
            chosen = window.length.clamp(max=self.fixed_n) - 1
        y = returns.gather(1, chosen[:, None]).squeeze(1)
        self.latest = (chosen, u)
        if rows == len(x.batch):
            return y
        rest = x.batch.reward[rows:] + x.discount()[rows:] * self.bootstrap(
            x, x.next_features[rows:]
        )
        return torch.cat([y, rest])
