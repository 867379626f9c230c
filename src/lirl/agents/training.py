"""The training loop (paper Algorithm 1): act, step, store, update.

:func:`train` runs SAC, DDPG and LIRL off-policy (:func:`_off_policy`) and PPO on-policy
(:func:`_on_policy`) on ``n_envs`` lock-stepped environments with one batched
``act`` per step (:func:`_collect`), networks on ``config.device``, until
``total_steps`` or ``max_seconds``. An agent may bring its own batch assembly
(``make_sampler``; LIRL's MAER + imagination) and hear of each stored step
(``observe``; LIRL's priorities and memory, Algorithm 1 lines 8–9); the loop is
the same for all. Training worlds may come from a curriculum, batches may mix in
planner transitions (prior data), and a DAgger warm start may train the actor first
(docs/training.md). The machinery lives once around them: TensorBoard and a progress bar
(:class:`~lirl.agents.run_log.RunLog`), periodic evaluation, atomic
checkpoints that hold everything a resume needs (networks, optimisers,
replay, RNG states, counters, config), and a clear stop on a NaN loss.

Resuming restores the agent, replay, counters and RNG streams exactly; the
environments are reset (seeded by the step counter), since a mid-episode
simulator state is not part of a checkpoint, so each env's open episode
becomes a truncation in the replay. Which directory a run may use, and which
settings a resume may change, is :mod:`lirl.agents.run_dir`'s to decide.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, NamedTuple

import gymnasium as gym
import numpy as np
import torch

from lirl.agents.checkpoint import (
    BEST,
    load_checkpoint,
    refused_unless_it_fits,
    remove_stale_partials,
    restore_newest,
    save_best,
    save_checkpoint,
    step_of,
)
from lirl.agents.config import DaggerConfig, RunConfig, config_from_dict, config_to_dict
from lirl.agents.controller import PolicyController, scale_action
from lirl.agents.dagger import run_dagger
from lirl.agents.device import resolve_device
from lirl.agents.errors import CheckpointError, DivergenceError, RunDirError
from lirl.agents.evaluate import run_episodes
from lirl.agents.factory import (
    action_dim,
    make_agent,
    make_env,
    make_training_env,
    make_vector_env,
)
from lirl.agents.initial_weights import load_initial_weights
from lirl.agents.ppo import PPO, gae
from lirl.agents.prior_data import PriorMixSampler, record_planner
from lirl.agents.replay import ReplayBuffer, Sampler, UniformSampler
from lirl.agents.run_dir import (
    check_new_run,
    claim_run_dir,
    clear_run,
    resume_settings,
    write_config,
)
from lirl.agents.run_log import EpisodeCsv, RunLog
from lirl.agents.symmetry import Mirror, MirrorSampler
from lirl.world.curriculum import CurriculumProgress
from lirl.world.env import CoverageEnv


@dataclass
class RunState:
    """Counters, RNGs and curriculum stage a resume must restore."""

    step: int = 0
    episodes: int = 0
    rng: np.random.Generator = field(default_factory=np.random.default_rng)
    curriculum: CurriculumProgress | None = None
    warm_steps: int = 0  # env steps the DAgger warm start took (0: not run yet)
    seconds: float = 0.0  # training wall-clock, summed over the calls that resumed the run
    best_score: float | None = None  # best periodic evaluation so far (checkpoints/best)
    _clock_origin: float | None = field(default=None, repr=False, compare=False)

    @classmethod
    def fresh(cls, config: RunConfig) -> RunState:
        progress = None if config.curriculum is None else CurriculumProgress(config.curriculum)
        return cls(rng=np.random.default_rng(config.seed), curriculum=progress)

    def start_clock(self) -> None:
        """Count wall-clock from now on, on top of the seconds already trained."""
        self._clock_origin = time.monotonic() - self.seconds

    def elapsed(self) -> float:
        """Training seconds so far (the saved total while the clock is not running)."""
        if self._clock_origin is None:
            return self.seconds
        return time.monotonic() - self._clock_origin

    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {
            "step": self.step,
            "episodes": self.episodes,
            "warm_steps": self.warm_steps,
            "seconds": self.elapsed(),
            "best_score": self.best_score,
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
        }
        if self.curriculum is not None:
            state["curriculum"] = self.curriculum.state_dict()
        if torch.cuda.is_initialized():  # the actor's noise on a GPU draws from its own stream
            state["cuda_rng"] = torch.cuda.get_rng_state_all()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.step = int(state["step"])
        self.episodes = int(state["episodes"])
        self.warm_steps = int(state.get("warm_steps", 0))
        self.seconds = float(state.get("seconds", 0.0))
        best = state.get("best_score")
        self.best_score = None if best is None else float(best)
        self._clock_origin = None
        self.rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])
        if "cuda_rng" in state and torch.cuda.is_available():
            # A run resumed on another machine restores the streams its GPUs share.
            saved = state["cuda_rng"][: torch.cuda.device_count()]
            torch.cuda.set_rng_state_all(saved)
        if self.curriculum is not None:
            self.curriculum.load_state_dict(state["curriculum"])


@dataclass
class Run:
    """Everything one training run holds; built by :func:`build_run`."""

    config: RunConfig
    out_dir: Path
    agent: Any
    state: RunState
    buffer: ReplayBuffer | None
    device: torch.device = field(default_factory=lambda: torch.device("cpu"))
    mirror: Mirror | None = None
    last_checkpoint: Path | None = None
    prior: ReplayBuffer | None = None  # planner transitions (RunConfig.prior_data)
    last_metrics: dict[str, float] = field(default_factory=dict)
    # Settings a resume changed: dotted config path → (saved, new).
    changes: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    lock: IO[str] | None = None  # run_dir.claim_run_dir's hold on out_dir

    def release(self) -> None:
        """Let another process train this run directory."""
        if self.lock is not None:
            self.lock.close()
            self.lock = None


def build_run(
    config: RunConfig, out_dir: Path, resume: bool = False, overwrite: bool = False
) -> Run:
    """A fresh run in ``out_dir``, or (``resume``) its newest checkpoint that loads.

    A fresh run refuses a directory holding another run unless ``overwrite``;
    a resume refuses a ``config`` that differs from the saved one in anything
    but :data:`~lirl.agents.run_dir.RESUMABLE` settings.
    """
    out_dir = Path(out_dir)
    if resume:
        lock = claim_run_dir(out_dir)  # before reading what another process may be writing
    else:
        check_new_run(out_dir, overwrite)
        parts = _parts(config)  # a config or env that fails to build leaves no directory
        if config.init_from is not None:  # and neither do weights that do not fit
            load_initial_weights(parts.agent, config)
        lock = claim_run_dir(out_dir)
    try:
        if resume:
            run = _resume(config, out_dir)
        else:
            state = RunState.fresh(config)
            run = Run(config, out_dir, parts.agent, state, parts.buffer, parts.device, parts.mirror)
            if overwrite:  # only now: a config or env that fails to build leaves the old run
                clear_run(out_dir)
        run.lock = lock
        run.prior = _record_prior(run.config)
        write_config(out_dir, run.config)
    except BaseException:
        lock.close()
        raise
    return run


def _record_prior(config: RunConfig) -> ReplayBuffer | None:
    """The planner's transitions, recorded again on resume: a pure function of the config,
    cheaper than storing hundreds of MB in every checkpoint."""
    if config.prior_data is None:
        return None
    env = make_training_env(config)
    try:
        return record_planner(env, config.prior_data, action_dim(env.action_space))
    finally:
        env.close()


class _Parts(NamedTuple):
    agent: Any
    buffer: ReplayBuffer | None
    device: torch.device
    mirror: Mirror | None


def _parts(config: RunConfig) -> _Parts:
    """A fresh agent (on its device) and (off-policy) replay buffer for ``config``'s env."""
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    device = resolve_device(config.device)
    env = make_env(config)
    try:
        agent = make_agent(config, env.observation_space, env.action_space, device)
        mirror = _mirror(config, env)
        if config.compile:
            # Only the loss graph: the optimiser step and Polyak update are already fused.
            # LIRL's is its SAC core's (MSPL's target inside; the world model's step is not).
            core = getattr(agent, "sac", agent)
            core.losses = torch.compile(core.losses)
        buffer = None
        if config.agent != "ppo":
            buffer = ReplayBuffer(
                env.observation_space,
                action_dim(env.action_space),
                config.buffer_capacity,
                config.n_envs,
            )
    finally:
        env.close()
    return _Parts(agent, buffer, device, mirror)


def _mirror(config: RunConfig, env: gym.Env[Any, Any]) -> Mirror | None:
    if not config.mirror:
        return None
    world = env.unwrapped
    if not isinstance(world, CoverageEnv):
        raise ValueError(f"mirror needs the coverage world's observation, not {config.env_id}")
    return Mirror(world.config)


def _resume(wanted: RunConfig, out_dir: Path) -> Run:
    if not (out_dir / "checkpoints").is_dir():
        raise RunDirError(
            f"{out_dir}: no checkpoints to resume from; start the run again with --overwrite"
        )
    remove_stale_partials(out_dir)
    return restore_newest(out_dir, lambda path: _restore(path, wanted, out_dir))[1]


def _restore(path: Path, wanted: RunConfig, out_dir: Path) -> Run:
    """The run saved at checkpoint ``path``; contents that do not fit are refused."""
    saved, arrays = load_checkpoint(path)
    with refused_unless_it_fits(path, "the saved config"):
        saved_config = config_from_dict(saved["config"])
    config, changes = resume_settings(saved_config, wanted, out_dir)
    agent, buffer, device, mirror = _parts(config)
    state = RunState.fresh(config)
    with refused_unless_it_fits(path, f"the saved {config.agent} run"):
        agent.load_state_dict(saved["agent"])
        state.load_state_dict(saved["run"])
        if buffer is not None:
            if arrays is None:
                raise CheckpointError(f"{path}: has no replay buffer to resume from")
            buffer.load_state_arrays(arrays)
    state.best_score = _best_kept(out_dir, state.best_score)
    if buffer is not None:
        # The envs restart: their open episodes end here, as truncations.
        pending = buffer.truncate_pending()
        if hasattr(agent, "reset_noise"):
            agent.reset_noise(pending)
    return Run(
        config, out_dir, agent, state, buffer, device, mirror, last_checkpoint=path, changes=changes
    )


def _payload(run: Run) -> dict[str, Any]:
    return {
        "config": config_to_dict(run.config),
        "agent": run.agent.state_dict(),
        "run": run.state.state_dict(),
        "agent_name": run.config.agent,
    }


def save(run: Run) -> Path:
    arrays = run.buffer.state_arrays() if run.buffer is not None else None
    run.last_checkpoint = save_checkpoint(
        run.out_dir, run.state.step, _payload(run), arrays, keep=run.config.keep_checkpoints
    )
    return run.last_checkpoint


def _best_kept(out_dir: Path, saved: float | None) -> float | None:
    """The score to beat after a resume: a best written after the checkpoint resumed from
    (the run was killed in between) still stands until a later evaluation beats it."""
    best = out_dir / "checkpoints" / BEST
    if not best.is_dir():
        return saved
    try:
        kept = load_checkpoint(best, with_buffer=False)[0]["run"].get("best_score")
    except (CheckpointError, KeyError):
        return saved  # a damaged best is replaced by the next evaluation
    scores = [float(x) for x in (saved, kept) if x is not None]
    return max(scores) if scores else None


def _keep_best(run: Run, result: dict[str, float]) -> None:
    """Write ``checkpoints/best`` when this evaluation beats every earlier one.

    Policies swing between checkpoints a few thousand updates apart (docs/training.md),
    so the newest is not the one to ship; SB3's EvalCallback keeps the best the same way.
    The score is coverage on a coverage world, the mean return elsewhere.
    """
    score = result.get("coverage", result.get("return"))
    if score is None or not np.isfinite(score):
        return
    if run.state.best_score is None or score > run.state.best_score:
        run.state.best_score = float(score)
        save_best(run.out_dir, run.state.step, _payload(run))


def train(config: RunConfig, out_dir: Path, resume: bool = False, overwrite: bool = False) -> Run:
    """Train to ``config.total_steps`` env steps; returns the finished run."""
    return train_run(build_run(config, out_dir, resume, overwrite))


def train_run(run: Run) -> Run:
    """Run the loop of a built run to ``run.config.total_steps``, save it, release it."""
    try:
        learn(run)
        if run.last_checkpoint is None or run.state.step > (step_of(run.last_checkpoint) or 0):
            save(run)
    finally:
        run.release()
    return run


def learn(run: Run) -> None:
    """The loop, with its log and episode CSV, until ``total_steps`` or ``max_seconds``.

    No final checkpoint: :func:`train_run` writes it, ``lirl bench train`` does not.
    """
    cfg, start = run.config, run.state.step
    run.state.start_clock()
    with (
        RunLog(run.out_dir / "tb", cfg.total_steps, start, cfg.progress) as log,
        EpisodeCsv(run.out_dir / "episodes.csv", start) as episodes,
    ):
        try:
            if cfg.warm_start is not None and run.state.warm_steps == 0:
                _warm_start(run, log, cfg.warm_start)
            if cfg.agent == "ppo":
                _on_policy(run, log, episodes)
            else:
                _off_policy(run, log, episodes)
        except DivergenceError as error:
            where = run.last_checkpoint or "none written yet"
            raise DivergenceError(
                f"training diverged at step {run.state.step}: {error}. "
                f"Last good checkpoint: {where}"
            ) from error


def _warm_start(run: Run, log: RunLog, config: DaggerConfig) -> None:
    """Train the actor by DAgger (a killed warm start runs again), then checkpoint."""
    env = make_training_env(run.config)
    try:
        run.state.warm_steps = run_dagger(
            run.agent,
            env,
            config,
            run.state.rng,
            lambda metrics, steps: log.scalars(metrics, steps, prefix="dagger/"),
        )
    finally:
        env.close()
    save(run)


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

    def add(
        self, reward: np.ndarray, terminated: np.ndarray, done: np.ndarray, infos: dict[str, Any]
    ) -> None:
        self.returns += reward
        curriculum = self.run.state.curriculum
        for e in np.flatnonzero(done):
            if curriculum is not None and curriculum.record(bool(terminated[e])):
                self.envs.call("set_stage", curriculum.stage)
                self.log.scalars({"stage": curriculum.stage}, self.run.state.step, "curriculum/")
            final = _final_info(infos, int(e))
            coverage, stage = final.get("coverage"), final.get("curriculum_stage")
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


def _true_next_obs(next_obs: Any, infos: dict[str, Any], done: np.ndarray) -> Any:
    """o_{t+1} per env: the final observation where an episode just ended."""
    if not done.any():
        return next_obs
    final = infos["final_obs"]
    if isinstance(next_obs, dict):
        out = {k: v.copy() for k, v in next_obs.items()}
        for e in np.flatnonzero(done):
            item = final[e] if not isinstance(final, dict) else {k: final[k][e] for k in out}
            for k in out:
                out[k][e] = item[k]
        return out
    out_arr = np.array(next_obs, copy=True)
    for e in np.flatnonzero(done):
        out_arr[e] = final[e]
    return out_arr


EVAL_METRICS = ("coverage", "t95_min", "path_efficiency", "collisions_per_min", "t95_over_bound")


def _evaluate(run: Run, log: RunLog) -> dict[str, float]:
    """Score the deterministic policy: the harness's paper metrics on a coverage world."""
    from lirl.evaluation.harness import run_episode, summarize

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
                run_episode(controller, world.config, seed + i) for i in range(cfg.eval_episodes)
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
        _keep_best(run, _evaluate(run, log))
    if _crossed(step, previous, cfg.checkpoint_every):
        save(run)


class _Clock:
    """The run's wall-clock limit (``max_seconds``), if any."""

    def __init__(self, seconds: float | None) -> None:
        self.end = None if seconds is None else time.monotonic() + seconds

    def running(self) -> bool:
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
    clock = _Clock(cfg.max_seconds)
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
            action[mean_rows] = run.agent.act(_select(obs, mean_rows), deterministic=True)
    next_obs, reward, terminated, truncated, infos = envs.step(scale_action(action, space))
    done = np.logical_or(terminated, truncated)
    written = buffer.add(
        obs, action, reward, _true_next_obs(next_obs, infos, done), terminated, done
    )
    observe = getattr(run.agent, "observe", None)
    if observe is not None:
        observe(obs, action, reward, written, infos, done)
    if hasattr(run.agent, "reset_noise") and done.any():
        run.agent.reset_noise(done)
    state.step += cfg.n_envs
    episodes.add(reward, terminated, done, infos)
    return next_obs


def _on_policy(run: Run, log: RunLog, csv_out: EpisodeCsv) -> None:
    """PPO: collect ``n_steps`` per env, GAE, ``n_epochs`` of minibatch updates."""
    cfg, state = run.config, run.state
    agent: PPO = run.agent
    pcfg = agent.config
    envs = make_vector_env(cfg)
    space = envs.single_action_space
    assert isinstance(space, gym.spaces.Box)
    episodes = _Episodes(run, log, csv_out, envs)
    T, n = pcfg.n_steps, cfg.n_envs
    clock = _Clock(cfg.max_seconds)
    try:
        obs, _ = envs.reset(seed=cfg.seed + state.step)
        while state.step < cfg.total_steps and clock.running():
            rollout_obs: list[Any] = []
            keys = ["action", "log_prob", "value", "reward", "terminated", "done", "next_value"]
            cols: dict[str, list[np.ndarray]] = {k: [] for k in keys}
            previous = state.step
            for _ in range(T):
                action, log_prob, value = agent.step(obs)
                next_obs, reward, terminated, truncated, infos = envs.step(
                    scale_action(action, space)
                )
                done = np.logical_or(terminated, truncated)
                rollout_obs.append(obs)
                cols["action"].append(action)
                cols["log_prob"].append(log_prob)
                cols["value"].append(value)
                cols["reward"].append(np.asarray(reward, dtype=np.float32))
                cols["terminated"].append(terminated.astype(np.float32))
                cols["done"].append(done.astype(np.float32))
                next_value = np.zeros(n, dtype=np.float32)
                if done.any():
                    true_next = _true_next_obs(next_obs, infos, done)
                    next_value[done] = agent.predict_value(_select(true_next, done))
                cols["next_value"].append(next_value)
                obs = next_obs
                state.step += n
                episodes.add(reward, terminated, done, infos)
            arr = {k: np.stack(v) for k, v in cols.items()}
            bootstrap = np.concatenate([arr["value"][1:], agent.predict_value(obs)[None]])
            not_done = 1.0 - arr["done"]
            next_values = bootstrap * not_done + arr["next_value"]
            advantage, returns = gae(
                arr["reward"],
                arr["value"],
                next_values,
                arr["terminated"],
                arr["done"],
                pcfg.gamma,
                pcfg.gae_lambda,
            )
            flat = {
                "obs": _stack_obs(rollout_obs),
                "action": arr["action"].reshape(T * n, -1).astype(np.float32),
                "log_prob": arr["log_prob"].reshape(-1).astype(np.float32),
                "value": arr["value"].reshape(-1).astype(np.float32),
                "advantage": advantage.reshape(-1).astype(np.float32),
                "returns": returns.reshape(-1).astype(np.float32),
            }
            run.last_metrics = agent.update(flat, state.rng)
            _periodic(run, log, previous)
    finally:
        envs.close()


def _select(obs: Any, mask: np.ndarray) -> Any:
    if isinstance(obs, dict):
        return {k: v[mask] for k, v in obs.items()}
    return obs[mask]


def _stack_obs(steps: list[Any]) -> Any:
    """(T, n_envs, ...) per key, flattened to (T·n_envs, ...)."""
    if isinstance(steps[0], dict):
        return {k: np.concatenate([s[k] for s in steps]) for k in steps[0]}
    return np.concatenate(steps).astype(np.float32)
