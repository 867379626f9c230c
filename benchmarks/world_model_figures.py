"""What the LIM world model predicts on office, and what it costs (paper §3.3).

Records random-action sequences of lirl/Office-v0 (training and held-out episodes
from different seeds, so different generated offices), trains the world model on
the training windows for ``--minutes``, then prints on held-out windows:

* the one-step and 5-step open-loop error (mean squared, maps and lidar in [0, 1])
  of the model given the real actions, against repeating the last frame and
  against the training set's mean frame;
* FLOPs (torch's FlopCounterMode) and median ms of one world-model train step, of
  one imagination of round(0.3 · 128) = 38 transitions with a SAC policy, and of one
  default SAC update at batch 128 beside them (same process, same load);

and saves 5-step imagined maps beside the real ones (finest two scales, coverage /
obstacle / frontier as RGB) to docs/figures/world_model_imagination.png.

    python benchmarks/world_model_figures.py --minutes 6
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from timing import median_seconds

import lirl  # noqa: F401
from lirl.evaluation.report import save_figure
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_imagination import Imagination, imagined_count, sac_policy
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.random_steps import record_random_steps
from lirl.learners.replay import SequenceBatch, SequenceSampler, UniformSampler
from lirl.learners.sac import SAC

CPU = torch.device("cpu")


def as_unit(obs: dict[str, torch.Tensor], t: int) -> dict[str, torch.Tensor]:
    """Step ``t`` of a sequence batch's observations, maps scaled to [0, 1]."""
    return {"maps": obs["maps"][:, t].float() / 255.0, "lidar": obs["lidar"][:, t].float()}


def errors(model: WorldModel, seq: SequenceBatch, mean: dict[str, torch.Tensor]) -> dict[str, Any]:
    """Per horizon k: MSE of the model, of repeat-last-frame and of the mean frame."""
    assert isinstance(seq.obs, dict)
    first = {k: v[:, 0] for k, v in seq.obs.items()}
    predicted = model.predict(first, seq.action)
    last = as_unit(seq.obs, 0)
    out: dict[str, Any] = {}
    for k in range(1, seq.length + 1):
        real = as_unit(seq.obs, k)
        for key in ("maps", "lidar"):
            out[f"{key}@{k}"] = {
                "model": float((predicted[k - 1][key] - real[key]).pow(2).mean()),
                "repeat_last": float((last[key] - real[key]).pow(2).mean()),
                "mean_frame": float((mean[key] - real[key]).pow(2).mean()),
            }
    return out


def cost(model: WorldModel, sampler: SequenceSampler, train: Any, space: gym.Space[Any]) -> None:
    from torch.utils.flop_counter import FlopCounterMode

    cfg = model.config
    agent = SAC(space, 2)  # default SAC encoder and heads, as in training
    imagination = Imagination(model, np.random.default_rng(0))
    starts = UniformSampler(np.random.default_rng(0)).sample(train, cfg.start_pool, CPU)
    imagination.refresh(starts.obs, 0)
    policy = sac_policy(agent)
    n = imagined_count(128, cfg.imagined_share)

    def step() -> None:
        model.train_step(sampler.sample(train, cfg.sequence_batch, cfg.sequence_length, CPU))

    def imagine() -> None:
        with torch.no_grad():
            imagination.transitions(policy, n)

    replay = UniformSampler(np.random.default_rng(1))

    def sac_update() -> None:
        agent.update(replay.sample(train, 128, CPU))

    jobs = (("world-model train step", step), ("imagination", imagine), ("SAC update", sac_update))
    for name, fn in jobs:
        fn()
        with FlopCounterMode(display=False) as counter:
            fn()
        ms = 1e3 * median_seconds(fn, 30, warmup=0)
        gflop = counter.get_total_flops() / 1e9
        print(
            f"{name}: {gflop:.3f} GFLOP, {ms:.1f} ms median of 30 ({gflop / ms * 1e3:.0f} GFLOP/s)"
        )
    print(
        f"  train step = {cfg.sequence_batch} windows × {cfg.sequence_length + 1} observations; "
        f"imagination = {n} transitions, {-(-n // cfg.horizon)} rollouts × T={cfg.horizon}"
    )


def picture(model: WorldModel, seq: SequenceBatch, path: Path) -> None:
    import matplotlib.pyplot as plt

    assert isinstance(seq.obs, dict)
    first = {k: v[:1, 0] for k, v in seq.obs.items()}
    predicted = model.predict(first, seq.action[:1])
    with torch.no_grad():  # the imagined row's first frame: o_0 through encoder and decoder
        reconstructed = model.decode(model.posterior(first).mean)["maps"][0]
    steps = seq.length + 1
    fig, axes = plt.subplots(4, steps, figsize=(1.6 * steps, 6.8))
    for t in range(steps):
        real = seq.obs["maps"][0, t].float() / 255.0
        imagined = reconstructed if t == 0 else predicted[t - 1]["maps"][0]
        for row, (maps, scale, label) in enumerate(
            [
                (real, 0, "real"),
                (imagined, 0, "imagined"),
                (real, 1, "real"),
                (imagined, 1, "imagined"),
            ]
        ):
            rgb = maps[3 * scale : 3 * scale + 3].permute(1, 2, 0).numpy()
            ax = axes[row, t]
            ax.imshow(rgb.clip(0, 1), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if t == 0:
                ax.set_ylabel(f"{label}\nscale {scale + 1}", fontsize=8)
            if row == 0:
                ax.set_title("o_0 (imagined: decoded)" if t == 0 else f"t+{t}", fontsize=8)
    fig.suptitle(
        "LIM: open-loop imagination from o_0 with the real actions "
        "(R coverage, G obstacle, B frontier)",
        fontsize=8,
    )
    print(f"saved {save_figure(fig, path)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=6.0)
    parser.add_argument(
        "--train-steps", type=int, default=20_000, help="env steps recorded for training"
    )
    parser.add_argument("--test-steps", type=int, default=2_000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--figure", type=Path, default=Path("docs/figures/world_model_imagination.png")
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    env = gym.make("lirl/Office-v0")
    train = record_random_steps(env, args.train_steps, seed=args.seed)
    test = record_random_steps(env, args.test_steps, seed=args.seed + 1000)
    cfg = LIMConfig()
    model = WorldModel(env.observation_space, 2, cfg)
    sampler = SequenceSampler(np.random.default_rng(args.seed))
    held = sampler.sample(test, 256, cfg.horizon, CPU)
    mean = {
        "maps": torch.from_numpy(train.obs["maps"][0, : train.filled[0]].mean(0) / 255.0).float(),
        "lidar": torch.from_numpy(train.obs["lidar"][0, : train.filled[0]].mean(0)).float(),
    }
    print(f"recorded {len(train)} training and {len(test)} held-out transitions of office")
    start, updates = time.perf_counter(), 0
    while time.perf_counter() - start < 60 * args.minutes:
        metrics = model.train_step(
            sampler.sample(train, cfg.sequence_batch, cfg.sequence_length, CPU)
        )
        updates += 1
        if updates % 500 == 0:
            with torch.no_grad():
                held_loss = model.losses(held)[1]["wm/neg_elbo"].item()
            print(
                f"  {updates} updates: train −ELBO {metrics['wm/neg_elbo']:.0f}, "
                f"held-out {held_loss:.0f}"
            )
    print(
        f"trained {updates} updates in {args.minutes} min ({updates * cfg.sequence_batch} windows)"
    )
    print("held-out MSE (k = steps ahead):    model  repeat-last  mean-frame")
    for key, row in errors(model, held, mean).items():
        print(f"  {key:9s} {row['model']:.4f}  {row['repeat_last']:.4f}  {row['mean_frame']:.4f}")
    picture(model, held, args.figure)
    cost(model, sampler, train, env.observation_space)


if __name__ == "__main__":
    main()
