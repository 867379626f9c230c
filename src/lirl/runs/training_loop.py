"""The training loop (paper Algorithm 1): act, step, store, update.

:func:`train` runs SAC, DDPG and LIRL off-policy (:func:`_off_policy`) and PPO on-policy
(:func:`_on_policy`) on ``n_envs`` lock-stepped environments with one batched
``act`` per step (:func:`_collect`), networks on ``config.device``, until
``total_steps``, ``max_seconds`` (this call) or ``total_seconds`` (the run, over its
resumes). An agent may bring its own batch assembly (``make_sampler``; LIRL's MAER +
imagination) and hear of each stored step (``observe``; LIRL's priorities and memory,
Algorithm 1 lines 8–9); the loop is the same for all. Training worlds may come from a
curriculum, batches may mix in planner transitions (prior data), and a DAgger warm start
may train the actor first (docs/training.md). The machinery lives once around them:
TensorBoard and a progress bar (:class:`~lirl.runs.run_log.RunLog`), periodic evaluation,
atomic checkpoints that hold everything a resume needs (networks, optimisers, replay, RNG
states, counters, config), and a clear stop on a NaN loss.

Resuming restores the agent, replay, counters and RNG streams exactly; the
environments are reset (seeded by the step counter), since a mid-episode
simulator state is not part of a checkpoint, so each env's open episode
becomes a truncation in the replay. Which directory a run may use, and which
settings a resume may change, is :mod:`lirl.runs.run_dir`'s to decide.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from lirl.evaluation.harness import run_episode, summarize
from lirl.learners.divergence import DivergenceError
from lirl.learners.mirror_symmetry import MirrorSampler
from lirl.learners.ppo import PPO
from lirl.learners.ppo_rollout import collect_rollout
from lirl.learners.replay import Sampler, UniformSampler
from lirl.learners.vector_env import scale_action, select_rows, true_next_obs
from lirl.runs.checkpoint import (
    step_of,
)
from lirl.runs.config import RunConfig
from lirl.runs.dagger import warm_start
from lirl.runs.factory import make_env, make_vector_env
from lirl.runs.mean_return import run_episodes
from lirl.runs.policy_controller import PolicyController
from lirl.runs.prior_data import PriorMixSampler
from lirl.runs.run_build import build_run
from lirl.runs.run_log import EpisodeCsv, RunLog
from lirl.runs.run_state import Run, RunState, keep_best, save
from lirl.runs.validation_maps import evaluation_worlds
from lirl.world.env import CoverageEnv


def train(
    config: RunConfig,
    out_dir: Path,
    resume: bool = False,
    overwrite: bool = False,
    on_built: Callable[[Run], None] | None = None,
) -> Run:
    """Train a run to ``config.total_steps`` env steps (or ``max_seconds``): the one entry point.

    Builds it (fresh, or with ``resume`` from its newest checkpoint that loads;
    :func:`lirl.runs.run_build.build_run`), shows it to ``on_built`` (the command line
    names what a resume changed), runs :func:`learn`, writes the final checkpoint and
    releases the directory.
    """
    run = build_run(config, out_dir, resume, overwrite)
    try:
        if on_built is not None:
            on_built(run)
        learn(run)
        if run.last_checkpoint is None or run.state.step > (step_of(run.last_checkpoint) or 0):
            save(run)
    finally:
        run.release()
    return run


def learn(run: Run) -> None:
    """The loop, with its log and episode CSV, until ``total_steps`` or ``max_seconds``.

    No final checkpoint: :func:`train` writes it, ``lirl bench train`` does not.
    """
    cfg, start = run.config, run.state.step
    run.state.start_clock()
    with (
        RunLog(run.out_dir / "tb", cfg.total_steps, start, cfg.progress) as log,
        EpisodeCsv(run.out_dir / "episodes.csv", start) as episodes,
    ):
        try:
            if cfg.warm_start is not None and run.state.warm_steps == 0:
                report = lambda metrics, steps: log.scalars(metrics, steps, prefix="dagger/")  # noqa: E731
                run.state.warm_steps = warm_start(run.agent, cfg, run.state.rng, report)
                save(run)  # a killed warm start runs again
            if cfg.agent == "ppo":
                _on_policy(run, log, episodes)
            else:
                _off_policy(run, log, episodes)
            log.finish(run.state.step)
        except DivergenceError as error:
            where = run.last_checkpoint or "none written yet"
            raise DivergenceError(
                f"training diverged at step {run.state.step}: {error}. "
                f"Last good checkpoint: {where}"
            ) from error


def _crossed(step: int, previous: int, every: int) -> int:
    """How many multiples of ``every`` lie in (previous, step]."""
    return step // every - previous // every


class _Episodes:
    """Per-env running return; reports finished episodes to the log and CSV, and
    counts each toward the curriculum, moving every env to the next stage on promotion."""

    def __init__(
        self,
        run: Run,
        log: RunLog,
        csv_out: EpisodeCsv,
        envs: gym.vector.SyncVectorEnv | gym.vector.AsyncVectorEnv,
    ) -> None:
        self.run, self.log, self.csv, self.envs = run, log, csv_out, envs
        self.returns = np.zeros(run.config.n_envs)
        if run.state.curriculum is not None:
            envs.call("set_stage", run.state.curriculum.stage)

    def add(self, reward: np.ndarray, done: np.ndarray, infos: dict[str, Any]) -> None:
        self.returns += reward
        curriculum = self.run.state.curriculum
        for e in np.flatnonzero(done):
            final = _final_info(infos, int(e))
            coverage, stage = final.get("coverage"), final.get("curriculum_stage")
            if (
                curriculum is not None
                and stage is not None
                and curriculum.record(
                    bool(final["curriculum_goal_reached"]), int(stage), int(final["curriculum_map"])
                )
            ):
                self.envs.call("set_stage", curriculum.stage)
                self.log.scalars({"stage": curriculum.stage}, self.run.state.step, "curriculum/")
            cov = None if coverage is None else float(coverage)
            state = self.run.state
            state.episodes += 1
            self.log.episode(state.step, float(self.returns[e]), cov)
            self.csv.row(
                state.step,
                state.episodes,
                float(self.returns[e]),
                cov,
                None if stage is None else int(stage),
                state.elapsed(),
            )
            self.returns[e] = 0.0


def _final_info(infos: dict[str, Any], e: int) -> dict[str, Any]:
    final = infos.get("final_info", {})
    return {k: v[e] for k, v in final.items() if not k.startswith("_")}


EVAL_METRICS = ("coverage", "t95_min", "path_efficiency", "collisions_per_min", "t95_over_bound")


def _evaluate(run: Run, log: RunLog) -> dict[str, float]:
    """Score the deterministic policy: the harness's paper metrics on a coverage world."""
    cfg = run.config
    if cfg.eval_episodes == 0:
        return {}
    env = make_env(cfg)
    try:
        assert isinstance(env.action_space, gym.spaces.Box)
        controller = PolicyController(run.agent, env.action_space)
        seed = 10_000 + cfg.seed
        world = env.unwrapped
        if isinstance(world, CoverageEnv):
            episodes = [
                run_episode(controller, scored, seed + i)
                for scored in evaluation_worlds(cfg, world.config)
                for i in range(cfg.eval_episodes)
            ]
            summary = summarize(episodes)
            result = {key: float(summary[key]["mean"]) for key in EVAL_METRICS}
            result["not_reached_95"] = float(summary["t95_min"]["not_reached"])
        else:
            result = run_episodes(controller, env, cfg.eval_episodes, seed=seed)
    finally:
        env.close()
    log.scalars(result, run.state.step, prefix="eval/")
    return result


def _periodic(run: Run, log: RunLog, previous: int) -> None:
    cfg, step = run.config, run.state.step
    if _crossed(step, previous, cfg.log_every):
        log.scalars(run.last_metrics, step, prefix="train/")
        log.tick(step)
    if _crossed(step, previous, cfg.eval_every):
        keep_best(run, _evaluate(run, log))
    if _crossed(step, previous, cfg.checkpoint_every):
        save(run)


class _Clock:
    """The run's wall-clock limits, if any: this call's ``max_seconds`` and the whole run's
    ``total_seconds`` (its training seconds summed over resumes)."""

    def __init__(self, config: RunConfig, state: RunState) -> None:
        seconds = config.max_seconds
        self.end = None if seconds is None else time.monotonic() + seconds
        self.total, self.state = config.total_seconds, state

    def running(self) -> bool:
        if self.total is not None and self.state.elapsed() >= self.total:
            return False
        return self.end is None or time.monotonic() < self.end


def _off_policy(run: Run, log: RunLog, csv_out: EpisodeCsv) -> None:
    """SAC / DDPG / LIRL: act, step, store (o, a, r, o′), update every ``update_every`` steps."""
    cfg, agent, buffer, state = run.config, run.agent, run.buffer, run.state
    assert buffer is not None
    envs = make_vector_env(cfg)
    make_sampler = getattr(agent, "make_sampler", None)
    sampler: Sampler = make_sampler(state.rng) if make_sampler else UniformSampler(state.rng)
    if run.mirror is not None:
        sampler = MirrorSampler(sampler, run.mirror, state.rng)
    if run.prior is not None and cfg.prior_data is not None:
        sampler = PriorMixSampler(sampler, run.prior, cfg.prior_data.share, state.rng)
    episodes = _Episodes(run, log, csv_out, envs)
    clock = _Clock(cfg, state)
    try:
        obs, _ = envs.reset(seed=cfg.seed + state.step)
        while state.step < cfg.total_steps and clock.running():
            previous = state.step
            obs = _collect(run, envs, obs, episodes)
            if state.step >= cfg.learning_starts and len(buffer) >= agent.batch_size:
                if cfg.critic_warmup:
                    agent.learn_policy = state.step >= cfg.learning_starts + cfg.critic_warmup
                rounds = _crossed(state.step, previous, cfg.update_every)
                for _ in range(rounds * cfg.gradient_steps):
                    run.last_metrics = agent.update(
                        sampler.sample(buffer, agent.batch_size, run.device)
                    )
            _periodic(run, log, previous)
    finally:
        envs.close()


def _collect(
    run: Run, envs: gym.vector.VectorEnv[Any, Any, Any], obs: Any, episodes: _Episodes
) -> Any:
    """One lock-stepped step of every env with one batched ``act``, stored in replay;
    returns the next observations (random actions until ``learning_starts``)."""
    cfg, state, buffer = run.config, run.state, run.buffer
    assert buffer is not None
    space = envs.single_action_space
    assert isinstance(space, gym.spaces.Box)
    if state.step < cfg.learning_starts:
        action = state.rng.uniform(-1, 1, (cfg.n_envs, *space.shape)).astype(np.float32)
    else:
        action = run.agent.act(obs)
        if cfg.mean_action_envs:
            mean_rows = np.arange(cfg.n_envs) < cfg.mean_action_envs
            action[mean_rows] = run.agent.act(select_rows(obs, mean_rows), deterministic=True)
    next_obs, reward, terminated, truncated, infos = envs.step(scale_action(action, space))
    done = np.logical_or(terminated, truncated)
    written = buffer.add(
        obs, action, reward, true_next_obs(next_obs, infos, done), terminated, done
    )
    observe = getattr(run.agent, "observe", None)
    if observe is not None:
        observe(obs, action, reward, written, infos, done)
    if hasattr(run.agent, "reset_noise") and done.any():
        run.agent.reset_noise(done)
    state.step += cfg.n_envs
    episodes.add(reward, done, infos)
    return next_obs


def _on_policy(run: Run, log: RunLog, csv_out: EpisodeCsv) -> None:
    """PPO: a rollout of ``n_steps`` per env (:mod:`lirl.learners.ppo_rollout`), then its update."""
    cfg, state = run.config, run.state
    agent: PPO = run.agent
    envs = make_vector_env(cfg)
    episodes = _Episodes(run, log, csv_out, envs)
    clock = _Clock(cfg, state)

    def counted(reward: np.ndarray, done: np.ndarray, infos: Any) -> None:
        state.step += cfg.n_envs
        episodes.add(reward, done, infos)

    try:
        obs, _ = envs.reset(seed=cfg.seed + state.step)
        while state.step < cfg.total_steps and clock.running():
            previous = state.step
            batch, obs = collect_rollout(agent, envs, obs, counted)
            run.last_metrics = agent.update(batch, state.rng)
            _periodic(run, log, previous)
    finally:
        envs.close()
