"""Steps per second and memory of one ``CoverageEnv`` with the full observation, on one thread.

The same run times the plain full-map reference observation
(:func:`lirl.world.reference.observation`) at the same poses and prints the
ratio, so the speed-up is measured, not assumed.
"""

from __future__ import annotations

import os
import platform
import resource
import time
import tracemalloc
from typing import Any

import numpy as np

from lirl.world import kernels, reference
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config


def _rss_mb() -> float:
    """Peak resident set size of this process so far (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _warm_up() -> None:
    """Compile every kernel on a small office map, so neither JIT time nor its memory is counted."""
    env = CoverageEnv(scenario_config("office"))
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    env.close()


def _traced_env_memory(scenario: str, seed: int, steps: int = 500) -> int:
    """Peak bytes NumPy and Python allocate for one env's construction, reset and steps.

    Traced separately because tracemalloc slows every allocation down.
    """
    tracemalloc.start()
    env = CoverageEnv(scenario_config(scenario))
    env.reset(seed=seed)
    for _ in range(steps):
        env.step(env.action_space.sample())
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    env.close()
    return peak


def _timed_steps(env: CoverageEnv, actions: np.ndarray) -> tuple[float, int]:
    """Seconds for the actions, resetting whenever an episode ends; and the resets."""
    resets = 0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets += 1
    return time.perf_counter() - start, resets


def run(
    scenario: str, steps: int, seed: int = 0, reference_steps: int = 200, repeats: int = 3
) -> dict[str, Any]:
    """Time ``repeats`` runs of ``steps`` random-action steps (resets included), and the reference.

    The median run is reported: on a shared virtual machine single runs vary by ±15 %.
    """
    _warm_up()
    baseline_rss = _rss_mb()
    traced_peak = _traced_env_memory(scenario, seed)
    env = CoverageEnv(scenario_config(scenario))
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(steps, 2)).astype(np.float32)
    runs = [_timed_steps(env, actions) for _ in range(repeats)]
    elapsed = float(np.median([seconds for seconds, _ in runs]))
    resets = sum(count for _, count in runs)
    world = env.world
    obs = env.config.observation
    maps = np.empty((obs.scales * kernels.CHANNELS, obs.size, obs.size), dtype=np.uint8)
    start = time.perf_counter()
    for _ in range(reference_steps):
        world.observe_maps(maps)
    kernel_obs_time = (time.perf_counter() - start) / reference_steps
    start = time.perf_counter()
    for _ in range(reference_steps):
        reference.observation(world)
    reference_obs_time = (time.perf_counter() - start) / reference_steps
    # A step with the reference observation costs the step minus our sampling plus the reference.
    step_time = elapsed / steps
    reference_step_time = step_time - kernel_obs_time + reference_obs_time
    return {
        "scenario": scenario,
        "steps": steps,
        "resets": resets,
        "map_cells": int(world.truth.size),
        "steps_per_sec": steps / elapsed,
        "steps_per_sec_runs": [steps / seconds for seconds, _ in runs],
        "observation_us": kernel_obs_time * 1e6,
        "reference_observation_us": reference_obs_time * 1e6,
        "reference_steps_per_sec": 1.0 / reference_step_time,
        "speedup_over_reference": reference_step_time / step_time,
        "peak_rss_mb": _rss_mb(),
        "rss_before_env_mb": baseline_rss,
        "env_traced_peak_mb": traced_peak / 2**20,
        "threads": os.environ.get("NUMBA_NUM_THREADS", "1"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "python": platform.python_version(),
    }
