"""Where a LIRL update's time goes, beside SAC's, on office observations (issue 8, "Speed").

Fills one replay with random-action office steps (the LIRL agent observes each,
so priorities and memory are real), then times, as medians over ``--repeats``:

* SAC: uniform batch assembly, and one update;
* LIRL without LIM (MAER + MSPL): batch
  assembly (P(i) draw, gather, K-step windows), the MSPL target alone
  (one target-encoder pass over the windows' distinct observations and one
  bootstrap pass), the memory read alone, and one whole update;
* LIRL with LIM: batch assembly (with imagination), imagination alone, the
  world-model step alone, one update with and one without the world-model step,
  and their mean at ``lim.train_every`` (one world-model step per k updates).

Same encoder, batch size and thread count for both. ``--clock cpu`` times this
process's CPU seconds, which a machine loaded by other jobs inflates less than
wall time.

    python benchmarks/lirl_update_profile.py --steps 3000 --batch 128 --repeats 30 --clock cpu
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from timing import median_seconds

import lirl  # noqa: F401
from lirl.learners.config import SACConfig
from lirl.learners.lirl.agent import LIRL
from lirl.learners.lirl.config import LIMConfig, LirlConfig
from lirl.learners.lirl.lim_imagination import imagined_count, sac_policy
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.replay import ReplayBuffer, UniformSampler
from lirl.learners.sac import SAC
from lirl.learners.sac_targets import TargetInputs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    parser.add_argument("--train-every", type=int, default=LIMConfig().train_every)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    env = gym.make("lirl/Office-v0")
    sac_config = SACConfig(batch_size=args.batch)
    space = env.observation_space
    agent = LIRL(space, 2, LirlConfig(lim=False), sac_config, capacity=10_000)
    model = WorldModel(space, 2, LIMConfig(train_every=args.train_every))
    full = LIRL(space, 2, LirlConfig(), sac_config, capacity=10_000, world_model=model)
    sac = SAC(env.observation_space, 2, sac_config)
    buffer = observed_random_steps(env, [agent, full], args.steps, 10_000)
    assert agent.writer is not None and agent.mspl is not None and agent.memory is not None
    print(f"replay {len(buffer)} office steps, memory {min(agent.writer.bank.count, 128)} entries")

    device = torch.device("cpu")
    uniform = UniformSampler(np.random.default_rng(1))
    sampler = agent.make_sampler(np.random.default_rng(1))
    full_sampler = full.make_sampler(np.random.default_rng(1))
    full_batch = full_sampler.sample(buffer, args.batch, device)
    while full_batch.sequences is None:  # the profile times the world-model step too
        full.sac.updates += 1
        full_batch = full_sampler.sample(buffer, args.batch, device)
    no_model_step = replace(full_batch, sequences=None)
    plain = uniform.sample(buffer, args.batch, device)
    batch = sampler.sample(buffer, args.batch, device)
    assert batch.window is not None
    distinct = len(batch.window.reward) * batch.window.horizon
    print(f"MSPL encodes {_rows(batch.window.obs)} distinct of {distinct} window observations")
    s = agent.sac
    imagination = full.imagination
    assert imagination is not None
    n_imagined = imagined_count(args.batch, model.config.imagined_share)

    def mspl_target() -> None:
        with torch.no_grad():
            x = TargetInputs(
                batch, s.target_encoder(batch.next_obs), s.actor, s.target_critic, s.value,
                s.target_value, s.alpha, s.config.gamma, target_encoder=s.target_encoder,
                features=s.encoder(batch.obs), critic=s.critic,
            )  # fmt: skip
            agent.mspl(x)  # type: ignore[misc]

    def memory_read() -> None:
        with torch.no_grad():
            agent.memory(torch.randn(args.batch, 256))  # type: ignore[misc]

    timed: list[tuple[str, Callable[[], object]]] = [
        ("SAC batch assembly (uniform)", lambda: uniform.sample(buffer, args.batch, device)),
        ("SAC update", lambda: sac.update(plain)),
        (
            "LIRL batch assembly (P(i), gather, windows)",
            lambda: sampler.sample(buffer, args.batch, device),
        ),
        ("LIRL MSPL target alone", mspl_target),
        ("LIRL memory read alone", memory_read),
        ("LIRL update (SAC + memory in s_t + MSPL target)", lambda: agent.update(batch)),
        (
            "LIRL + LIM batch assembly (+ imagined rows, sequences)",
            lambda: full_sampler.sample(buffer, args.batch, device),
        ),
        (
            f"LIRL + LIM: imagination alone ({n_imagined} rows, one rollout)",
            lambda: imagination.transitions(sac_policy(full.sac), n_imagined),
        ),
        ("LIRL + LIM: world-model step alone", lambda: model.train_step(full_batch.sequences)),
        (
            "LIRL + LIM update (+ z_t, u_t in s_t, world-model step)",
            lambda: full.update(full_batch),
        ),
        ("LIRL + LIM update without the world-model step", lambda: full.update(no_model_step)),
    ]
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    rows = [(name, 1e3 * median_seconds(fn, args.repeats, clock=clock)) for name, fn in timed]
    k = args.train_every
    with_step, without = rows[-2][1], rows[-1][1]
    mean = (with_step + (k - 1) * without) / k
    rows.append((f"LIRL + LIM update, mean at train_every = {k}", mean))
    print(f"median {args.clock} ms per call")
    for name, ms in rows:
        print(f"{name:58s} {ms:8.2f} ms")


def observed_random_steps(
    env: gym.Env[Any, Any], agents: list[LIRL], steps: int, capacity: int
) -> ReplayBuffer:
    """A replay of ``steps`` random-action steps that every agent observes (priorities,
    memory writes), as a training loop would have stored them."""
    buffer = ReplayBuffer(env.observation_space, 2, capacity, 1)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(steps):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        nxt, reward, term, trunc, info = env.step(action)
        done = np.array([term or trunc])
        batched = {k: v[None] for k, v in obs.items()}
        next_batched = {k: v[None] for k, v in nxt.items()}
        written = buffer.add(
            batched, action[None], np.array([reward]), next_batched, np.array([term]), done
        )
        infos = {k: np.array([info[k]]) for k in ("coverage_rate", "collided")}
        for a in agents:
            a.observe(batched, action[None], np.array([reward]), written, infos, done)
        obs = nxt if not done[0] else env.reset()[0]
    return buffer


def _rows(obs: object) -> int:
    return len(obs["maps"]) if isinstance(obs, dict) else len(obs)  # type: ignore[arg-type]


if __name__ == "__main__":
    main()
