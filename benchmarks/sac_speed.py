"""Speed and memory of SAC on the office scenario, ours vs Stable-Baselines3.

Both libraries get the same encoder (lirl's scale-grouped CNN + lidar MLP, as
an SB3 features extractor), the same batch size and the same random replay
contents. Printed:

* seconds per gradient update and their ratio (SB3 ÷ ours);
* measured env steps/s of training on office once learning has started (each
  library's own loop: ours at one update per ``--update-every`` steps, SB3 at its
  default of one per step), and their ratio;
* achieved GFLOP/s of our update (FLOPs counted by torch's FlopCounterMode)
  beside the machine's measured fp32 matmul rate;
* bytes per stored transition and the resident size of a 1e5-transition buffer.

    python benchmarks/sac_speed.py --threads 1 --batch 128
"""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import lirl  # noqa: F401
from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.observation_encoder import make_encoder
from lirl.learners.replay import ReplayBuffer, UniformSampler
from lirl.learners.sac import SAC


def rss_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def matmul_gflops(n: int = 2048, reps: int = 5) -> float:
    a, b = torch.rand(n, n), torch.rand(n, n)
    a @ b
    t = time.perf_counter()
    for _ in range(reps):
        a @ b
    return reps * 2 * n**3 / (time.perf_counter() - t) / 1e9


def collect(env: gym.Env[Any, Any], steps: int, seed: int) -> list[tuple[Any, ...]]:
    out = []
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        a = env.action_space.sample()
        nxt, r, term, trunc, info = env.step(a)
        out.append((obs, a, r, nxt, term, trunc, info))
        obs = nxt if not (term or trunc) else env.reset()[0]
    return out


def time_ours(space: gym.Space[Any], data: list[Any], batch: int, updates: int) -> dict[str, float]:
    from torch.utils.flop_counter import FlopCounterMode

    agent = SAC(space, 2, SACConfig(batch_size=batch))
    buffer = ReplayBuffer(space, 2, capacity=len(data) + 10)
    for obs, a, r, nxt, term, trunc, _ in data:
        buffer.add(
            {k: v[None] for k, v in obs.items()}, a[None], np.array([r]),
            {k: v[None] for k, v in nxt.items()}, np.array([term]), np.array([term or trunc]),
        )  # fmt: skip
    sampler = UniformSampler(np.random.default_rng(0))
    cpu = torch.device("cpu")
    for _ in range(3):
        agent.update(sampler.sample(buffer, batch, cpu))
    with FlopCounterMode(display=False) as counter:
        agent.update(sampler.sample(buffer, batch, cpu))
    flops = counter.get_total_flops()
    t = time.perf_counter()
    for _ in range(updates):
        agent.update(sampler.sample(buffer, batch, cpu))
    per_update = (time.perf_counter() - t) / updates
    return {"s_per_update": per_update, "gflop_per_update": flops / 1e9}


def time_sb3(env: gym.Env[Any, Any], data: list[Any], batch: int, updates: int) -> float:
    model = sb3_model(env, batch, len(data) + 10, learning_starts=0)
    for obs, a, r, nxt, term, _, info in data:
        model.replay_buffer.add(
            {k: v[None] for k, v in obs.items()}, {k: v[None] for k, v in nxt.items()},
            a[None], np.array([r]), np.array([term]), [info],
        )  # fmt: skip
    model._logger = __import__("stable_baselines3.common.logger", fromlist=["x"]).configure(
        None, [""]
    )
    model.train(gradient_steps=3, batch_size=batch)
    t = time.perf_counter()
    model.train(gradient_steps=updates, batch_size=batch)
    return (time.perf_counter() - t) / updates


def sb3_model(env: gym.Env[Any, Any], batch: int, buffer_size: int, learning_starts: int) -> Any:
    """SB3's SAC with lirl's encoder as its features extractor (the same network as ours)."""
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

    class LirlEncoder(BaseFeaturesExtractor):
        def __init__(self, observation_space: gym.spaces.Dict) -> None:
            encoder = make_encoder(observation_space, EncoderConfig())
            super().__init__(observation_space, int(encoder.feature_dim))
            self.encoder = encoder

        def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
            # SB3 hands maps over as float in [0, 255]; undo its cast.
            return self.encoder({"maps": obs["maps"].to(torch.uint8), "lidar": obs["lidar"]})

    return SB3SAC(
        "MultiInputPolicy", env, batch_size=batch, buffer_size=buffer_size,
        learning_starts=learning_starts,
        policy_kwargs={"features_extractor_class": LirlEncoder, "net_arch": [256, 256],
                       "normalize_images": False},
        device="cpu", verbose=0, seed=0,
    )  # fmt: skip


def learning_phase_steps_per_s(run: Any, warmup: int, steps: int) -> float:
    """Env steps/s after learning starts: time(warmup + steps) − time(warmup alone)."""
    start = time.perf_counter()
    run(warmup)
    warm = time.perf_counter() - start
    start = time.perf_counter()
    run(warmup + steps)
    return steps / (time.perf_counter() - start - warm)


def training_steps_per_s(
    batch: int, update_every: int, threads: int, steps: int
) -> dict[str, float]:
    """Both libraries' own training loops on lirl/Office-v0, one env, same encoder and batch."""
    import tempfile

    from lirl.runs.config import RunConfig
    from lirl.runs.training_loop import train

    warmup = batch

    def ours(total: int) -> None:
        config = RunConfig(
            agent="sac", env_id="lirl/Office-v0", total_steps=total, n_envs=1,
            buffer_capacity=warmup + steps + 10, learning_starts=warmup,
            update_every=update_every, eval_episodes=0, checkpoint_every=10**9,
            torch_threads=threads, progress=False, sac=SACConfig(batch_size=batch),
        )  # fmt: skip
        with tempfile.TemporaryDirectory() as out:
            train(config, Path(out))

    def sb3(total: int) -> None:
        model = sb3_model(gym.make("lirl/Office-v0"), batch, warmup + steps + 10, warmup)
        model.learn(total_timesteps=total)

    return {
        "ours": learning_phase_steps_per_s(ours, warmup, steps),
        "sb3": learning_phase_steps_per_s(sb3, warmup, steps),
    }


def memory_figures(space: gym.Space[Any]) -> dict[str, float]:
    gc.collect()
    before = rss_bytes()
    buffer = ReplayBuffer(space, 2, capacity=100_000, n_envs=2)
    for arr in [*buffer.obs.values(), buffer.action, buffer.reward]:
        arr.fill(1)  # touch every page: resident, not just reserved
    resident = rss_bytes() - before
    return {"bytes_per_transition": buffer.bytes_per_transition(), "resident_1e5": resident}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--updates", type=int, default=20)
    parser.add_argument("--update-every", type=int, default=2, help="our env steps per update")
    parser.add_argument("--train-steps", type=int, default=200, help="timed training steps")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    env = gym.make("lirl/Office-v0")
    space = env.observation_space
    data = collect(env, 1_000, seed=0)
    ours = time_ours(space, data, args.batch, args.updates)
    sb3 = time_sb3(env, data, args.batch, max(5, args.updates // 4))
    rate = matmul_gflops()
    sps = training_steps_per_s(args.batch, args.update_every, args.threads, args.train_steps)
    mem = memory_figures(space)
    print(f"threads={args.threads} batch={args.batch}")
    print(f"ours  {ours['s_per_update'] * 1e3:7.1f} ms/update   SB3 {sb3 * 1e3:7.1f} ms/update"
          f"   per-update ratio SB3/ours = {sb3 / ours['s_per_update']:.2f}x")  # fmt: skip
    print(f"training env steps/s (measured, learning phase): ours {sps['ours']:6.1f} "
          f"(1 update / {args.update_every} steps)  SB3 {sps['sb3']:6.1f} (1 update / step)  "
          f"ratio ours/SB3 = {sps['ours'] / sps['sb3']:.2f}x")  # fmt: skip
    print(f"our update: {ours['gflop_per_update']:.3f} GFLOP -> "
          f"{ours['gflop_per_update'] / ours['s_per_update']:.1f} GFLOP/s achieved; "
          f"machine fp32 matmul {rate:.1f} GFLOP/s")  # fmt: skip
    print(f"replay: {mem['bytes_per_transition']} bytes/transition; 1e5 transitions "
          f"resident {mem['resident_1e5'] / 1e9:.2f} GB (SB3's DictReplayBuffer stores o and o' "
          "twice)")  # fmt: skip


if __name__ == "__main__":
    main()
