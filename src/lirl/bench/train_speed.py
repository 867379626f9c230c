"""Throughput of the real training loop: env steps/s, updates/s, and FLOPs against the machine.

:func:`run` builds a run with :func:`lirl.agents.training.build_run` and drives it
with :func:`lirl.agents.training.learn` — the loop ``lirl train`` runs, not a copy —
for a wall-clock budget (``RunConfig.max_seconds``), with evaluation and
checkpoints switched off. The agent's ``update`` is wrapped by a meter, so the
rates count from the first update (the random-action warm-up before
``learning_starts`` would flatter them). After the loop, one update on a batch
from the run's own replay and one batched ``act`` are counted with
``torch.utils.flop_counter.FlopCounterMode``; a square fp32 matmul, timed before
and after in the same process on the same device and thread count, gives the
machine's rate to compare the achieved rate with.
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

from lirl.agents.config import RunConfig
from lirl.agents.replay import UniformSampler
from lirl.agents.training import Run, build_run, learn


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
        self.start_step = 0

    def __call__(self, *args: Any, **kwargs: Any) -> dict[str, float]:
        now = time.perf_counter()
        out: dict[str, float] = self.inner(*args, **kwargs)
        _synchronize(self.run.device)
        end = time.perf_counter()
        if self.first_seconds is None:
            self.first_seconds = end - now
            self.start_time, self.start_step = end, self.run.state.step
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


def run(config: RunConfig, seconds: float, out_dir: Path | None = None) -> dict[str, Any]:
    """Run the training loop of ``config`` for ``seconds`` and report its throughput."""
    if config.agent == "ppo":
        raise ValueError("lirl bench train measures off-policy agents (replay updates), not ppo")
    with tempfile.TemporaryDirectory(prefix="lirl-bench-") as scratch:
        training = build_run(bench_config(config, seconds), Path(out_dir or scratch))
        matmul_before = matmul_gflops(training.device)
        meter = _UpdateMeter(training)
        training.agent.update = meter
        start = time.perf_counter()
        learn(training)
        end = time.perf_counter()
        training.agent.update = meter.inner
        matmul_after = matmul_gflops(training.device)
        return _report(training, meter, start, end, (matmul_before, matmul_after))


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
