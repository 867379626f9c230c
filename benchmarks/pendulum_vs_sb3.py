"""Correctness check against Stable-Baselines3: SAC and PPO on Pendulum-v1.

Trains ours and SB3's with matching settings for ``--steps`` env steps per
seed, then scores each with 10 deterministic evaluation episodes. One line of
JSON per (library, algorithm, seed) is appended to ``--out``; ``--report``
prints mean ± 95 % CI per library. Not part of the test suite (SB3 is a dev
dependency only). Run one process at a time::

    python benchmarks/pendulum_vs_sb3.py --algo sac --lib ours --seed 0
    python benchmarks/pendulum_vs_sb3.py --report
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from lirl.evaluation.metrics import summarize

EVAL_EPISODES = 10

# SB3's tuned PPO for Pendulum-v1 (rl-baselines3-zoo), less gSDE and VecNormalize:
# the issue asks for a Gaussian policy with a state-independent log-std.
PPO_ZOO = {
    "n_envs": 4,
    "n_steps": 1024,
    "gae_lambda": 0.95,
    "gamma": 0.9,
    "n_epochs": 10,
    "ent_coef": 0.0,
    "learning_rate": 1e-3,
    "clip_range": 0.2,
    "batch_size": 64,
}


def evaluate(act: object, seed: int) -> float:
    env = gym.make("Pendulum-v1")
    returns = []
    for i in range(EVAL_EPISODES):
        obs, _ = env.reset(seed=100_000 + seed * 100 + i)
        done, total = False, 0.0
        while not done:
            obs, r, term, trunc, _ = env.step(act(obs))  # type: ignore[operator]
            total += float(r)
            done = term or trunc
        returns.append(total)
    return float(np.mean(returns))


def run_sb3(algo: str, steps: int, seed: int) -> tuple[float, float]:
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.env_util import make_vec_env

    t0 = time.perf_counter()
    if algo == "sac":
        model = SAC("MlpPolicy", "Pendulum-v1", seed=seed, device="cpu", verbose=0)
    else:
        kw = dict(PPO_ZOO)
        envs = make_vec_env("Pendulum-v1", n_envs=int(kw.pop("n_envs")), seed=seed)
        model = PPO("MlpPolicy", envs, seed=seed, device="cpu", verbose=0, **kw)  # type: ignore[arg-type]
    model.learn(steps)
    sps = steps / (time.perf_counter() - t0)
    return evaluate(lambda o: model.predict(o, deterministic=True)[0], seed), sps


def run_ours(algo: str, steps: int, seed: int) -> tuple[float, float]:
    from lirl.learners.config import PPOConfig, SACConfig
    from lirl.runs.config import RunConfig
    from lirl.runs.policy_controller import PolicyController
    from lirl.runs.training_loop import train

    if algo == "sac":
        config = RunConfig(
            agent="sac", env_id="Pendulum-v1", total_steps=steps, n_envs=1, seed=seed,
            learning_starts=100, update_every=1, sac=SACConfig(batch_size=256),
            eval_episodes=0, progress=False, checkpoint_every=steps,
        )  # fmt: skip
    else:
        z = PPO_ZOO
        config = RunConfig(
            agent="ppo", env_id="Pendulum-v1", total_steps=steps, n_envs=int(z["n_envs"]),
            seed=seed, eval_episodes=0, progress=False, checkpoint_every=steps,
            ppo=PPOConfig(
                n_steps=int(z["n_steps"]), gae_lambda=z["gae_lambda"], gamma=z["gamma"],
                n_epochs=int(z["n_epochs"]), learning_rate=z["learning_rate"],
                clip_range=z["clip_range"], minibatch_size=int(z["batch_size"]),
            ),
        )  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        run = train(config, Path(tmp))
        sps = steps / (time.perf_counter() - t0)
    space = gym.make("Pendulum-v1").action_space
    controller = PolicyController(run.agent, space)  # type: ignore[arg-type]
    return evaluate(lambda o: controller.act(o), seed), sps


def report(path: Path) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    groups: dict[tuple[str, str], list[dict[str, float]]] = {}
    for row in rows:
        groups.setdefault((row["algo"], row["lib"]), []).append(row)
    for (algo, lib), rs in sorted(groups.items()):
        x = np.array([r["return"] for r in rs])
        stat = summarize(x)  # Student-t: with 3 seeds the 95 % CI is 4.3 standard errors
        sps = np.mean([r["steps_per_s"] for r in rs])
        print(
            f"{algo:4s} {lib:5s} seeds={len(x)} final return {stat.mean:8.1f} ± {stat.ci95:6.1f} "
            f"(95% CI)  per-seed {np.round(x, 1).tolist()}  {sps:6.1f} steps/s"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--algo", choices=("sac", "ppo"), default="sac")
    parser.add_argument("--lib", choices=("ours", "sb3"), default="ours")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("runs/bench/pendulum.jsonl"))
    parser.add_argument("--report", action="store_true")
    args = parser.parse_args()
    if args.report:
        report(args.out)
        return
    torch.set_num_threads(args.threads)
    fn = run_ours if args.lib == "ours" else run_sb3
    ret, sps = fn(args.algo, args.steps, args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    row = {"algo": args.algo, "lib": args.lib, "seed": args.seed, "steps": args.steps,
           "return": ret, "steps_per_s": sps, "threads": args.threads}  # fmt: skip
    with args.out.open("a") as f:
        f.write(json.dumps(row) + "\n")
    print(json.dumps(row))


if __name__ == "__main__":
    main()
