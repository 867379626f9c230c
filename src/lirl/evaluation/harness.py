"""The evaluation harness: every controller scored the same way (§4.2.1).

One episode = reset with a seed, step until terminated/truncated (or the
controller reports ``done``), record the trace, compute
:func:`lirl.evaluation.metrics.episode_metrics`.  Each episode records why it
ended (``END_REASONS``), so a stuck run never reads like one that ran out of
time (issue 9, §2).  Episodes are independent,
so a run may spread them over worker processes; each episode's result
depends only on (agent, config, seed), so serial and parallel runs agree.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from lirl.evaluation import metrics
from lirl.evaluation.progress import Progress
from lirl.planners.registry import Controller, make_planner
from lirl.world.config import EnvConfig
from lirl.world.env import CoverageEnv

# Why an episode ended: the coverage goal; the time cap; no new coverage for the stall
# time; the controller had nothing left (``controller.done``); the caller's --max-steps.
END_REASONS = ("goal", "collision", "time_limit", "stalled", "done", "max_steps")

RULE_COUNTS = ("escapes", "stall_sampled_steps")  # lirl.evaluation.escape_rules, per episode
SUMMARY_KEYS = (
    "coverage",
    "t90_min",
    "t95_min",
    "t99_min",
    "path_efficiency",
    "collisions_per_min",
    "overlap_pct",
    "total_turning_rad",
    "t95_over_bound",
    "planner_ms_per_step",
)


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation run: an agent, a world, seeds ``seed .. seed + episodes − 1``.

    ``agent`` names the agent in results; ``controller`` builds its controller for an
    episode's seed (picklable, for worker processes). Without one, ``agent`` must name a
    planner; a learned agent's comes from :func:`lirl.runs.agent_lookup.controller_factory`.
    """

    agent: str
    env: EnvConfig
    episodes: int = 5
    seed: int = 0
    workers: int = 1
    max_steps: int | None = None
    plot_dir: str | None = None
    curve_points: int = 400
    stochastic: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    controller: Callable[[int], Controller] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"episodes must be positive, got {self.episodes}")
        if self.seed < 0:  # numpy's own message ("expected non-negative integer") names nothing
            raise ValueError(f"seed must be a non-negative integer, got {self.seed}")
        if self.workers < 1:
            raise ValueError(f"workers must be positive, got {self.workers}")
        if self.max_steps is not None and self.max_steps < 1:
            raise ValueError(f"max_steps must be positive, got {self.max_steps}")
        if self.controller is None:
            make_planner(self.agent)  # a name that is no planner fails here, not in a worker
            if self.stochastic:
                raise ValueError(f"--stochastic is for learned agents, not planner {self.agent!r}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "agent": self.agent,
            "env": self.env.to_dict(),
            "episodes": self.episodes,
            "seed": self.seed,
            "workers": self.workers,
            "max_steps": self.max_steps,
            "plot_dir": self.plot_dir,
            "stochastic": self.stochastic,
            **self.extra,
        }


def _curve(times: np.ndarray, coverage: np.ndarray, points: int) -> list[list[float]]:
    idx = np.unique(np.linspace(0, len(times) - 1, min(points, len(times))).astype(int))
    return [[float(times[i]) / 60.0, float(coverage[i])] for i in idx]


def run_episode(
    agent: str | Controller,
    config: EnvConfig,
    seed: int,
    *,
    max_steps: int | None = None,
    path_png: Path | str | None = None,
    video: Path | str | None = None,
    frame_every: int = 4,
    curve_points: int = 400,
    label: str | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Run one episode and return its metrics (JSON-ready), the coverage curve and timings.

    ``agent`` is the controller to run, or the name of a planner; ``label`` names it in
    the path picture's title and the progress (default: the planner's name). With
    ``progress`` the episode shows how far it is in simulated time (a bar on a terminal,
    plain lines elsewhere), then what it writes.
    """
    env = CoverageEnv(config, render_mode="rgb_array" if video is not None else None)
    controller = make_planner(agent, seed) if isinstance(agent, str) else agent
    name = label if label is not None else (agent if isinstance(agent, str) else "agent")
    obs, info = env.reset(seed=seed)
    controller.reset(env)
    world = env.world
    times, cov, xy, th = [0.0], [info["coverage"]], [info["pose"][:2]], [info["pose"][2]]
    frames = [env.render()] if video is not None else []
    think = 0.0
    steps = 0
    end: str  # one of END_REASONS, set where the loop stops
    with Progress(
        f"{name} episode (simulated min)",
        env.episode_time_cap / 60.0,
        enabled=progress,
        shown=lambda minutes: f"{minutes:.1f}",
    ) as shown:
        while True:
            t0 = time.perf_counter()
            action = controller.act(obs, info)
            think += time.perf_counter() - t0
            obs, _, terminated, truncated, info = env.step(action)
            steps += 1
            times.append(info["sim_time"])
            cov.append(info["coverage"])
            xy.append(info["pose"][:2])
            th.append(info["pose"][2])
            if video is not None and steps % frame_every == 0:
                frames.append(env.render())
            if progress:
                shown.update(info["sim_time"] / 60.0, f"coverage {100.0 * info['coverage']:.1f} %")
            if terminated:  # the goal, or a collision in a world that ends there
                end = "collision" if info["coverage"] < env.config.episode.goal_coverage else "goal"
                break
            if truncated:
                out_of_time = info["sim_time"] >= env.episode_time_cap - 1e-9
                end = "time_limit" if out_of_time else "stalled"
                break
            if getattr(controller, "done", False):
                end = "done"
                break
            if max_steps is not None and steps >= max_steps:
                end = "max_steps"
                break
    trace = metrics.EpisodeTrace(
        times_s=np.asarray(times),
        coverage=np.asarray(cov),
        xy=np.asarray(xy, dtype=np.float64),
        theta=np.asarray(th),
        collisions=int(info["collisions"]),
        sim_time_s=float(info["sim_time"]),
    )
    result: dict[str, Any] = {
        "seed": seed,
        "steps": steps,
        "end": end,
        **metrics.episode_metrics(
            trace,
            reachable_area_m2=world.reachable_area,
            swath_width_m=world.swath_width,
            max_speed_mps=config.robot.max_linear_speed,
        ),
        "planner_ms_per_step": 1e3 * think / max(steps, 1),
        "reachable_area_m2": world.reachable_area,
        "curve": _curve(trace.times_s, trace.coverage, curve_points),
    }
    rule_counts = getattr(controller, "rule_counts", None)  # a learned agent's escape rules
    if rule_counts is not None:
        result.update(rule_counts())
    if path_png is not None:
        from lirl.world.render import EpisodeFacts, save_path_png  # matplotlib only when drawn

        shown.note(f"{name}: drawing {path_png}")
        save_path_png(
            world,
            env.path,
            path_png,
            times=times,
            facts=EpisodeFacts(
                agent=name,
                map_name=world_name(config),
                coverage_pct=result["coverage"],
                minutes=trace.sim_time_s / 60.0,
                collisions=trace.collisions,
            ),
        )
        result["path_png"] = str(path_png)
    if video is not None:
        from lirl.world.render import save_video  # imageio only when drawn

        kept = [f for f in frames if f is not None]
        shown.note(f"{name}: writing {video} ({len(kept)} frames)")
        save_video(kept, video)
        result["video"] = str(video)
    env.close()
    return result


def world_name(config: EnvConfig) -> str:
    """A short name of the world an episode ran in: the map file's, or the scenario's."""
    if config.map_path is not None:
        return Path(config.map_path).name
    if config.map_seed is None:
        return config.scenario
    return f"{config.scenario} (map_seed {config.map_seed})"


def _episode_job(
    args: tuple[
        str, Callable[[int], Controller] | None, dict[str, Any], int, int | None, str | None, int
    ],
) -> dict[str, Any]:
    agent, make, env_dict, seed, max_steps, plot_dir, points = args
    png = Path(plot_dir) / f"path_seed{seed}.png" if plot_dir else None
    return run_episode(
        make(seed) if make is not None else agent,
        EnvConfig.from_dict(env_dict),
        seed,
        max_steps=max_steps,
        path_png=png,
        curve_points=points,
        label=agent,
    )


def summarize(episodes: list[dict[str, Any]]) -> dict[str, dict[str, float | int]]:
    """Mean, std, 95 % CI and the count of missing values (e.g. 95 % not reached) per metric."""
    out: dict[str, dict[str, float | int]] = {}
    rules = [k for k in RULE_COUNTS if all(k in e for e in episodes)]  # when the rules ran
    for key in (*SUMMARY_KEYS, *rules):
        values = [float(e[key]) for e in episodes]
        s = metrics.summarize(values).as_dict()
        s["not_reached"] = sum(1 for v in values if math.isnan(v))
        out[key] = s
    return out


def count_end_reasons(episodes: list[dict[str, Any]]) -> dict[str, int]:
    """How many episodes ended for each of ``END_REASONS`` (zeros included)."""
    counts = dict.fromkeys(END_REASONS, 0)
    for e in episodes:
        counts[e["end"]] += 1
    return counts


def evaluate(config: EvalConfig, progress: bool = True) -> dict[str, Any]:
    """All episodes of a run (in seed order) plus their summary and the config that made them."""
    return evaluate_many([config], progress)[0]


def evaluate_many(configs: Sequence[EvalConfig], progress: bool = True) -> list[dict[str, Any]]:
    """Several runs (one per map of a corpus, say) in one pool of ``configs[0].workers``
    processes, so workers never idle between runs; each result is what :func:`evaluate`
    gives for its config."""
    if not configs:
        raise ValueError("evaluate_many needs at least one run")
    jobs = []
    for config in configs:
        if config.plot_dir:
            Path(config.plot_dir).mkdir(parents=True, exist_ok=True)
        env_dict = config.env.to_dict()
        jobs += [
            (
                config.agent,
                config.controller,
                env_dict,
                config.seed + k,
                config.max_steps,
                config.plot_dir,
                config.curve_points,
            )
            for k in range(config.episodes)
        ]
    results: dict[int, dict[str, Any]] = {}
    workers = configs[0].workers
    with Progress(f"{configs[0].agent} episodes", len(jobs), enabled=progress) as bar:
        if workers == 1:
            for index, job in enumerate(jobs):
                results[index] = _episode_job(job)
                bar.advance()
        else:
            ctx = get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                futures = {pool.submit(_episode_job, job): index for index, job in enumerate(jobs)}
                for fut in as_completed(futures):
                    results[futures[fut]] = fut.result()
                    bar.advance()
    out, first = [], 0
    for config in configs:
        episodes = [results[first + k] for k in range(config.episodes)]
        first += config.episodes
        out.append(
            {
                "config": config.to_dict(),
                "episodes": episodes,
                "summary": summarize(episodes),
                "end_reasons": count_end_reasons(episodes),
            }
        )
    return out
