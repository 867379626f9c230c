"""Throughput of the real training loop: env steps/s, updates/s, and FLOPs against the machine.

:func:`run` builds a run with :func:`lirl.runs.run_build.build_run` and drives it
with :func:`lirl.runs.training_loop.learn` — the loop ``lirl train`` runs, not a copy —
for a wall-clock budget (``RunConfig.max_seconds``), with evaluation and
checkpoints switched off. The agent's ``update`` is wrapped by a meter, so the
rates count from the first update (the random-action warm-up before
``learning_starts`` would flatter them). After the loop, one update on a batch
from the run's own replay and one batched ``act`` are counted with
``torch.utils.flop_counter.FlopCounterMode``; a square fp32 matmul, timed before
and after in the same process on the same device and thread count, gives the
machine's rate to compare the achieved rate with.

A run of hours trains on a replay of 10⁴–10⁵ steps, and LIRL's cost depends on it
(MSPL's windows overlap less in a large replay, so its target encodes more
distinct observations). :func:`prefill` puts that replay in place before the
clock starts: random-action env steps stored by the loop itself, then, for an
agent with a world model, world-model training steps on it, so the termination
head that shapes imagination is no longer the untrained one.
"""

from __future__ import annotations

import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from lirl.learners.replay import SequenceSampler, UniformSampler
from lirl.runs.config import RunConfig
from lirl.runs.run_build import build_run
from lirl.runs.run_state import Run
from lirl.runs.training_loop import learn


class _UpdateMeter:
    """Wraps ``agent.update``: counts updates and their time from the end of the first
    one (which pays for ``torch.compile`` when that is on; reported on its own)."""

    def __init__(self, run: Run) -> None:
        self.run = run
        self.inner = run.agent.update
        self.count = 0
        self.seconds = 0.0
        self.first_seconds: float | None = None
        self.start_time: float | None = None
        self.start_cpu = 0.0  # process CPU seconds at start_time
        self.start_step = 0

    def __call__(self, *args: Any, **kwargs: Any) -> dict[str, float]:
        now = time.perf_counter()
        out: dict[str, float] = self.inner(*args, **kwargs)
        _synchronize(self.run.device)
        end = time.perf_counter()
        if self.first_seconds is None:
            self.first_seconds = end - now
            self.start_time, self.start_step = end, self.run.state.step
            self.start_cpu = time.process_time()
        else:
            self.seconds += end - now
            self.count += 1
        return out


def _synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def matmul_gflops(device: torch.device, size: int = 1024, repeats: int = 10) -> float:
    """fp32 ``size``² matmul rate, best of three timings of ``repeats`` products."""
    a = torch.randn(size, size, device=device)
    b = torch.randn(size, size, device=device)
    a @ b
    best = float("inf")
    for _ in range(3):
        _synchronize(device)
        start = time.perf_counter()
        for _ in range(repeats):
            a @ b
        _synchronize(device)
        best = min(best, time.perf_counter() - start)
    return 2.0 * size**3 * repeats / best / 1e9


def _flops(fn: Any, *args: Any) -> int:
    with FlopCounterMode(display=False) as counter:
        fn(*args)
    return int(counter.get_total_flops())


def bench_config(config: RunConfig, seconds: float) -> RunConfig:
    """``config`` as the benchmark runs it: ``seconds`` of wall time, no eval, no checkpoint."""
    return replace(
        config,
        total_steps=10**12,
        max_seconds=seconds,
        eval_episodes=0,
        eval_every=10**12,
        checkpoint_every=10**12,
        log_every=10**12,
        progress=False,
    )


def prefill(training: Run, steps: int, world_model_steps: int = 0) -> int:
    """Store ``steps`` random-action env steps in the replay, untimed and with no update;
    then ``world_model_steps`` world-model training steps on it (agents with one);
    returns how many world-model steps it took.

    The steps are the loop's own (:func:`learn` with ``learning_starts`` beyond them), so
    the agent hears of each (LIRL's priorities, memory writes). The envs' open episodes
    then end as truncations, as on a resume, and the timed loop starts with fresh envs.
    """
    if steps < 0 or world_model_steps < 0:
        raise ValueError(
            f"--prefill and --world-model-warmup must be ≥ 0, got {steps}, {world_model_steps}"
        )
    if world_model_steps and not steps:
        raise ValueError("--world-model-warmup trains on the prefilled replay: give --prefill")
    if not steps:
        return 0
    timed = training.config
    training.config = replace(
        timed, total_steps=steps, learning_starts=steps + timed.n_envs, max_seconds=None
    )
    learn(training)
    training.config = timed
    assert training.buffer is not None
    pending = training.buffer.truncate_pending()
    if hasattr(training.agent, "reset_noise"):
        training.agent.reset_noise(pending)
    model = getattr(training.agent, "world_model", None)
    if model is None or not world_model_steps:
        return 0
    sequences = SequenceSampler(np.random.default_rng(timed.seed))
    lim = model.config
    for _ in range(world_model_steps):
        batch = sequences.sample(
            training.buffer, lim.sequence_batch, lim.sequence_length, training.device
        )
        model.train_step(batch)
    return world_model_steps


def run(
    config: RunConfig,
    seconds: float,
    out_dir: Path | None = None,
    prefill_steps: int = 0,
    world_model_steps: int = 0,
) -> dict[str, Any]:
    """Run the training loop of ``config`` for ``seconds`` and report its throughput,
    after :func:`prefill` of ``prefill_steps`` and ``world_model_steps``."""
    if config.agent == "ppo":
        raise ValueError("lirl bench train measures off-policy agents (replay updates), not ppo")
    with tempfile.TemporaryDirectory(prefix="lirl-bench-") as scratch:
        training = build_run(bench_config(config, seconds), Path(out_dir or scratch))
        warmed = prefill(training, prefill_steps, world_model_steps)
        assert training.buffer is not None  # off-policy
        replay_before = len(training.buffer)
        matmul_before = matmul_gflops(training.device)
        meter = _UpdateMeter(training)
        training.agent.update = meter
        start = time.perf_counter()
        learn(training)
        end, cpu = time.perf_counter(), time.process_time()
        training.agent.update = meter.inner
        matmul_after = matmul_gflops(training.device)
        report = _report(training, meter, start, end, (matmul_before, matmul_after))
        report |= {
            # The steadier figure on a shared machine: a process waiting for a core uses none.
            "cpu_ms_per_update": 1e3 * (cpu - meter.start_cpu) / max(meter.count, 1),
            "prefill": prefill_steps,
            "world_model_warmup": warmed,  # 0 for an agent without a world model
            "replay_at_start": replay_before,
            "replay_at_end": len(training.buffer),
        }
        return report


def _report(
    training: Run,
    meter: _UpdateMeter,
    start: float,
    end: float,
    matmul: tuple[float, float],
) -> dict[str, Any]:
    cfg, agent, buffer, device = training.config, training.agent, training.buffer, training.device
    assert buffer is not None
    if meter.start_time is None or meter.count == 0:
        raise ValueError(
            f"no update ran in {cfg.max_seconds} s (learning_starts={cfg.learning_starts}); "
            "give the benchmark more --seconds"
        )
    learning = end - meter.start_time
    rng = np.random.default_rng(0)
    # The agent's own batch assembly where it has one (LIRL: windows, imagined rows).
    make_sampler = getattr(agent, "make_sampler", None)
    sampler = make_sampler(rng) if make_sampler else UniformSampler(rng)
    update_flops = _flops(agent.update, sampler.sample(buffer, agent.batch_size, device))
    obs = UniformSampler(rng).sample(buffer, cfg.n_envs, device).obs
    host = {k: v.cpu().numpy() for k, v in obs.items()} if isinstance(obs, dict) else obs.cpu()
    act_flops = _flops(agent.act, host)
    updates_per_sec = meter.count / learning
    matmul_rate = float(np.mean(matmul))
    achieved = update_flops * updates_per_sec / 1e9
    return {
        "agent": cfg.agent,
        "env_id": cfg.env_id,
        "device": str(device),
        "device_name": _device_name(device),
        "n_envs": cfg.n_envs,
        "batch_size": agent.batch_size,
        "update_every": cfg.update_every,
        "gradient_steps": cfg.gradient_steps,
        "mirror": cfg.mirror,
        "compile": cfg.compile,
        "torch_threads": cfg.torch_threads,
        "encoder": {
            "conv_channels": cfg.encoder.conv_channels,
            "conv_layers": cfg.encoder.conv_layers,
            "feature_dim": cfg.encoder.feature_dim,
        },
        "seconds": end - start,
        "learning_seconds": learning,
        "env_steps": training.state.step - meter.start_step,
        "updates": meter.count,
        "env_steps_per_sec": (training.state.step - meter.start_step) / learning,
        "updates_per_sec": updates_per_sec,
        "update_ms": 1e3 * meter.seconds / meter.count,
        "update_time_fraction": meter.seconds / learning,
        "first_update_s": meter.first_seconds,
        "gflop_per_update": update_flops / 1e9,
        "gflop_per_act": act_flops / 1e9,
        "achieved_gflops": achieved,
        "update_gflops": update_flops / (meter.seconds / meter.count) / 1e9,
        "matmul_gflops": matmul_rate,
        "matmul_gflops_before_after": list(matmul),
        "fraction_of_matmul_rate": achieved / matmul_rate,
        "episodes": training.state.episodes,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "load_average_1min": os.getloadavg()[0],
    }


def _device_name(device: torch.device) -> str:
    if device.type == "cuda":
        return torch.cuda.get_device_name(device)
    return platform.processor() or platform.machine()
