"""How much of the next observation the robot's own motion predicts (issue 21).

Drives held-out office variants (``scenario_config("office", map_seed=s)``, seeds used
nowhere else) with uniform random actions and prints, for 1..5 steps open loop from
every recorded frame, the mean squared error over the maps in [0, 1] of:

* repeating the last frame;
* the kinematic warp from the actions alone (``lirl.world.egocentric_warp.warp_maps``,
  applied k times), collisions unknown to it;
* the same warp stopped where the obstacles in the robot's own maps stop it
  (``contact_pose_change``, ``lim.contacts``);
* the same warp to the true next poses (the env's ``info["pose"]``), the part of the
  error that is not the motion's;
* LIM's open-loop ``predict`` after ``--lim-updates`` world-model steps on random steps
  of another office variant (``--train-seed``), plain (the paper's), with the
  kinematic prior (``lim.prior = "kinematic"``: the warp plus a learned residual), and
  with that prior and the swept-disc reward (``lim.reward = "swept"``), the same small
  sizes and the same batches; ``--lim-updates 0`` leaves them out;

then the warp's error per channel; R_area from the warp's swept disc against the env's
(no learning: ``warp_maps(..., swept_area=)``, the rise of its coverage), and r from the
warp with known contacts (that R_area minus the collision penalty where it stops);
each LIM's imagined reward (open loop, along the same steps) against the env's reward and
its area term R_area, as MSE and as R² = 1 − MSE / Var (0: no better than the mean
reward); the median time of one warp of 128 observations; the command line and the
1-minute load average. ``--figure PATH`` also draws one held-out window: the real maps
t+1..t+5 (finest scale) above each prediction.

    python benchmarks/warp_prediction_error.py
    python benchmarks/warp_prediction_error.py --lim-updates 1000 \
        --figure docs/figures/kinematic_prior_prediction.png
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shlex
import sys
import time

import numpy as np
import torch

from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.random_steps import record_random_steps
from lirl.learners.replay import SequenceSampler
from lirl.world.config import EnvConfig
from lirl.world.egocentric_warp import contact_pose_change, warp_maps
from lirl.world.env import CoverageEnv
from lirl.world.kernels import CHANNELS
from lirl.world.scenarios import scenario_config

CPU = torch.device("cpu")
HORIZON = 5
CHANNEL_NAMES = ("coverage", "obstacle", "frontier")
# The world-model test's small sizes (tests/learners/test_world_model.py), 16 windows a batch.
LIM = LIMConfig(latent_dim=16, hidden_dim=64, feature_dim=64, decoder_channels=8)
# The LIMs compared: the paper's, with the kinematic prior, and that with the swept-disc reward.
VARIANTS = {
    "plain": LIM,
    "kinematic": dataclasses.replace(LIM, prior="kinematic"),
    "kinematic, swept reward": dataclasses.replace(LIM, prior="kinematic", reward="swept"),
    "kinematic, contacts, swept reward": dataclasses.replace(
        LIM, prior="kinematic", reward="swept", contacts=True
    ),
}
WARP_BATCH = 128


def pose_in_frame(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """(dx, dy, dθ) of ``after`` in the robot's frame at ``before``, per row."""
    d = after[:, :2] - before[:, :2]
    c, s = np.cos(before[:, 2]), np.sin(before[:, 2])
    turn = np.angle(np.exp(1j * (after[:, 2] - before[:, 2])))
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], turn], axis=1)


def record(seed: int, steps: int) -> tuple[EnvConfig, dict[str, np.ndarray]]:
    """Maps, actions, poses and episode numbers of ``steps`` random steps on one variant."""
    env = CoverageEnv(scenario_config("office", map_seed=seed))
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    maps, lidar, actions, poses, episodes = [obs["maps"]], [obs["lidar"]], [], [info["pose"]], [0]
    rewards: list[float] = []
    areas: list[float] = []
    episode = 0
    for _ in range(steps):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(action)
        rewards.append(float(reward))
        areas.append(info["reward_area"])
        maps.append(obs["maps"])
        lidar.append(obs["lidar"])
        poses.append(info["pose"])
        episodes.append(episode)
        if terminated or truncated:  # the next frame starts a new episode
            episode += 1
            obs, info = env.reset()
            actions.append(np.zeros(2, np.float32))
            rewards.append(0.0)  # no transition: windows never span an episode's end
            areas.append(0.0)
            maps.append(obs["maps"])
            lidar.append(obs["lidar"])
            poses.append(info["pose"])
            episodes.append(episode)
    actions.append(np.zeros(2, np.float32))
    rewards.append(0.0)
    areas.append(0.0)
    return env.config, {
        "rewards": np.array(rewards),
        "areas": np.array(areas),
        "maps": np.stack(maps),
        "lidar": np.stack(lidar),
        "actions": np.stack(actions),
        "poses": np.array(poses, dtype=np.float64),
        "episodes": np.array(episodes),
    }


def trained_models(updates: int, seed: int) -> dict[str, WorldModel]:
    """Each of :data:`VARIANTS`, ``updates`` steps on the same batches of 600 random
    steps of office variant ``seed``, from the same initial weights (torch seed 0)."""
    env = CoverageEnv(scenario_config("office", map_seed=seed))
    buffer = record_random_steps(env, 600, seed=seed)
    models = {}
    for name, config in VARIANTS.items():
        torch.manual_seed(0)
        model = WorldModel(env.observation_space, 2, config, world=env.config)
        sampler = SequenceSampler(np.random.default_rng(seed))
        for _ in range(updates):
            model.train_step(sampler.sample(buffer, LIM.sequence_batch, LIM.sequence_length, CPU))
        models[name] = model
    return models


def errors(
    config: EnvConfig, run: dict[str, np.ndarray], models: dict[str, WorldModel]
) -> dict[str, np.ndarray]:
    """Squared errors summed per horizon and channel (maps; ``reward:M`` and ``area:M``
    per horizon for model M's reward head, ``rewards`` the real ones), and the number
    of windows."""
    maps, actions, poses, episodes = run["maps"], run["actions"], run["poses"], run["episodes"]
    starts = np.array(
        [t for t in range(len(maps) - HORIZON) if episodes[t] == episodes[t + HORIZON]]
    )
    channels = maps.shape[1]
    names = ("repeat", "actions", "contacts", "poses", *models)
    sums: dict[str, np.ndarray] = {name: np.zeros((HORIZON, channels)) for name in names}
    window = starts[:, None] + np.arange(HORIZON)[None, :]
    obs = {k: torch.from_numpy(run[k][starts]) for k in ("maps", "lidar")}
    predicted = {
        name: model.predict(obs, torch.from_numpy(actions[window]).float())
        for name, model in models.items()
    }
    last = maps[starts].astype(np.float64) / 255.0
    from_actions = maps[starts]
    from_contacts = maps[starts]
    from_poses = maps[starts]
    for k in range(1, HORIZON + 1):
        step = starts + k - 1
        change = pose_in_frame(poses[step], poses[step + 1])
        swept_area = np.empty(len(starts))
        from_actions = warp_maps(from_actions, actions[step], config, swept_area=swept_area)
        real_area = run["areas"][step]
        sums.setdefault("areas", np.zeros((HORIZON, 2)))[k - 1] += (
            real_area.sum(),
            (real_area**2).sum(),
        )
        sums.setdefault("area:warp", np.zeros(HORIZON))[k - 1] += (
            (config.area_reward(swept_area) - real_area) ** 2
        ).sum()
        stop_at, stopped = contact_pose_change(from_contacts, actions[step], config)
        from_contacts = warp_maps(
            from_contacts, actions[step], config, pose_change=stop_at, swept_area=swept_area
        )
        warp_reward = config.area_reward(swept_area) - config.reward.collision_penalty * stopped
        from_poses = warp_maps(from_poses, actions[step], config, pose_change=change)
        real = maps[starts + k].astype(np.float64) / 255.0
        real_reward = run["rewards"][step]
        sums.setdefault("reward:warp", np.zeros(HORIZON))[k - 1] += (
            (warp_reward - real_reward) ** 2
        ).sum()
        sums.setdefault("rewards", np.zeros((HORIZON, 2)))[k - 1] += (
            real_reward.sum(),
            (real_reward**2).sum(),
        )
        for m in models:
            guess_reward = predicted[m][k - 1]["reward"].double().numpy()
            for key, target in (("reward", real_reward), ("area", run["areas"][step])):
                sums.setdefault(f"{key}:{m}", np.zeros(HORIZON))[k - 1] += (
                    (guess_reward - target) ** 2
                ).sum()
        for name, guess in (
            ("repeat", last),
            ("actions", from_actions.astype(np.float64) / 255.0),
            ("contacts", from_contacts.astype(np.float64) / 255.0),
            ("poses", from_poses.astype(np.float64) / 255.0),
            *((m, predicted[m][k - 1]["maps"].double().numpy()) for m in models),
        ):
            sums[name][k - 1] += ((guess - real) ** 2).mean(axis=(2, 3)).sum(axis=0)
    return {**sums, "count": np.array(len(starts))}


def picture(
    config: EnvConfig, run: dict[str, np.ndarray], models: dict[str, WorldModel], path: str
) -> None:
    """One held-out window, finest scale as RGB (coverage, obstacle, frontier): the real
    maps t+1..t+5 and each prediction of them from o_t and the actions."""
    import matplotlib.pyplot as plt

    from lirl.evaluation.report import save_figure

    maps, actions, episodes = run["maps"], run["actions"], run["episodes"]
    start = next(
        (
            t
            for t in range(len(maps) // 2, len(maps) - HORIZON)
            if episodes[t] == episodes[t + HORIZON]
            and np.abs(actions[t : t + HORIZON, 0]).min() > 0.3
        ),
        None,
    )  # mid-episode, driving
    if start is None:
        raise SystemExit(f"no {HORIZON}-step driving window to draw: give more --steps")
    window = torch.from_numpy(actions[start : start + HORIZON][None]).float()
    obs = {k: torch.from_numpy(run[k][start : start + 1]) for k in ("maps", "lidar")}
    rows: dict[str, list[np.ndarray]] = {"real": [], "warp from actions": []}
    moved = maps[start]
    for k in range(1, HORIZON + 1):
        rows["real"].append(maps[start + k].astype(np.float64) / 255.0)
        moved = warp_maps(moved, actions[start + k - 1], config)
        rows["warp from actions"].append(moved.astype(np.float64) / 255.0)
    for name, model in models.items():
        rows[f"LIM, {name}"] = [p["maps"][0].double().numpy() for p in model.predict(obs, window)]
    fig, axes = plt.subplots(len(rows), HORIZON, figsize=(1.6 * HORIZON, 1.7 * len(rows)))
    for r, (label, frames) in enumerate(rows.items()):
        for k, frame in enumerate(frames):
            ax = axes[r, k]
            ax.imshow(frame[:3].transpose(1, 2, 0).clip(0, 1), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if k == 0:
                ax.set_ylabel(label.replace(", ", ",\n"), fontsize=7)
            if r == 0:
                ax.set_title(f"t+{k + 1}", fontsize=8)
    fig.suptitle(
        "open loop from o_t with the real actions, finest scale (R coverage, G obstacle, "
        "B frontier)",
        fontsize=8,
    )
    print(f"saved {save_figure(fig, path)}")


def warp_time(config: EnvConfig, run: dict[str, np.ndarray]) -> float:
    """Median ms of one warp of WARP_BATCH recorded observations (what LIM warps per batch)."""
    maps = np.resize(run["maps"], (WARP_BATCH, *run["maps"].shape[1:]))
    actions = np.resize(run["actions"], (WARP_BATCH, 2))
    warp_maps(maps, actions, config)  # compiles the kernels
    times = []
    for _ in range(5):
        start = time.perf_counter()
        warp_maps(maps, actions, config)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def print_area_reward(totals: dict[str, np.ndarray], count: int) -> None:
    """The reward read off the warp with no learning, against the env's, per horizon:
    R_area of the disc painted along the actions' arcs, and that of the warp with known
    contacts minus the collision penalty where the known obstacles stop it, against r."""
    mean, square = totals["areas"][:, 0] / count, totals["areas"][:, 1] / count
    variance = square - mean**2
    mean_r, square_r = totals["rewards"][:, 0] / count, totals["rewards"][:, 1] / count
    variance_r = square_r - mean_r**2
    print("\nthe reward read off the warp (no learning) against the env's:\n")
    print(
        "| k steps ahead | Var R_area | R_area from the actions' warp: MSE, R² "
        "| Var r | r from the warp with known contacts: MSE, R² |"
    )
    print("|---|---|---|---|---|")
    for k in range(HORIZON):
        mse = totals["area:warp"][k] / count
        mse_r = totals["reward:warp"][k] / count
        print(
            f"| {k + 1} | {variance[k]:.4f} | {mse:.4f}, {1 - mse / variance[k]:.2f} "
            f"| {variance_r[k]:.4f} | {mse_r:.4f}, {1 - mse_r / variance_r[k]:.2f} |"
        )


def print_rewards(totals: dict[str, np.ndarray], count: int, models: dict[str, WorldModel]) -> None:
    """The imagined reward's MSE and R² against the env's reward, per horizon and model."""
    mean, square = totals["rewards"][:, 0] / count, totals["rewards"][:, 1] / count
    variance = square - mean**2
    print("\nimagined reward (reward head, open loop) against the env's reward r and R_area:\n")
    header = [f"{m}: MSE r, R² r, MSE R_area" for m in models]
    print("| k steps ahead | Var r | " + " | ".join(header) + " |")
    print("|---|---|" + "---|" * len(header))
    for k in range(HORIZON):
        cells = []
        for m in models:
            mse = totals[f"reward:{m}"][k] / count
            area = totals[f"area:{m}"][k] / count
            cells.append(f"{mse:.4f}, {1 - mse / variance[k]:.2f}, {area:.4f}")
        print(f"| {k + 1} | {variance[k]:.4f} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[101, 102])
    parser.add_argument("--steps", type=int, default=400, help="random steps per variant")
    parser.add_argument(
        "--lim-updates", type=int, default=150, help="world-model steps of each LIM (0: none)"
    )
    parser.add_argument("--train-seed", type=int, default=7, help="office variant LIM learns on")
    parser.add_argument("--figure", default=None, help="draw one held-out window here (PNG)")
    args = parser.parse_args()
    start = time.perf_counter()
    torch.set_num_threads(1)
    models = trained_models(args.lim_updates, args.train_seed) if args.lim_updates else {}
    trained = time.perf_counter() - start
    totals: dict[str, np.ndarray] = {}
    for seed in args.seeds:
        config, run = record(seed, args.steps)
        for name, value in errors(config, run, models).items():
            totals[name] = totals.get(name, 0) + value
        if args.figure and seed == args.seeds[0]:
            picture(config, run, models, args.figure)
        if seed == args.seeds[0]:
            warp_ms = warp_time(config, run)
    count = int(totals["count"])
    names = ("repeat", "actions", "contacts", "poses", *models)
    mse = {name: totals[name] / count for name in names}
    print(
        f"office variants {args.seeds}, {args.steps} uniform random steps each: {count} "
        f"windows of {HORIZON} steps; MSE over the maps in [0, 1] (all scales and channels)"
    )
    if models:
        print(
            f"LIM: {args.lim_updates} updates of 16 windows on 600 random steps of office "
            f"variant {args.train_seed} ({trained:.0f} s for all)"
        )
    header = ["repeat last frame", "warp from actions", "warp, known contacts"]
    header += ["warp to true poses"]
    header += [f"LIM, {name}" for name in models]
    print("\n| k steps ahead | " + " | ".join(header) + " |")
    print("|---|" + "---|" * len(header))
    for k in range(HORIZON):
        row = [f"{mse[name][k].mean():.4f}" for name in names]
        print(f"| {k + 1} | " + " | ".join(row) + " |")
    print("\nwarp from actions, MSE per channel (mean over scales):\n")
    print("| k steps ahead | " + " | ".join(CHANNEL_NAMES) + " |")
    print("|---|" + "---|" * len(CHANNEL_NAMES))
    scales = mse["actions"].shape[1] // CHANNELS
    for k in range(HORIZON):
        per = mse["actions"][k].reshape(scales, CHANNELS).mean(axis=0)
        print(f"| {k + 1} | " + " | ".join(f"{v:.4f}" for v in per) + " |")
    print_area_reward(totals, count)
    if models:
        print_rewards(totals, count, models)
    print(f"\none warp of a batch of {WARP_BATCH} observations: {warp_ms:.1f} ms (median of 5)")
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
    elapsed = time.perf_counter() - start
    print(f"\n    {command}")
    print(
        f"{elapsed:.1f} s; 1-minute load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"
    )


if __name__ == "__main__":
    main()
