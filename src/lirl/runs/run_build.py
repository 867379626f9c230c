"""Build a run: a fresh one in an empty directory, or the newest checkpoint that loads.

Which directory a run may use, and which settings a resume may change, is
:mod:`lirl.runs.run_dir`'s to decide; this module puts the parts together (agent on its
device, replay, mirror, planner prior data, initial weights) and restores a checkpoint
into them, refusing contents that do not fit.
"""

from __future__ import annotations

from contextlib import closing
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import torch

from lirl.learners.mirror_symmetry import Mirror
from lirl.learners.replay import ReplayBuffer
from lirl.runs.checkpoint import (
    load_checkpoint,
    refused_unless_it_fits,
    remove_stale_partials,
    restore_newest,
    set_aside_corrupt,
)
from lirl.runs.config import RunConfig, check_trains, config_from_dict
from lirl.runs.device import resolve_device
from lirl.runs.errors import CheckpointError, CorruptCheckpointError, RunDirError
from lirl.runs.factory import action_dim, make_agent, make_env, make_training_env
from lirl.runs.initial_weights import load_initial_weights
from lirl.runs.prior_data import record_planner
from lirl.runs.run_dir import (
    asides,
    check_new_run,
    claim_run_dir,
    clear_run,
    holds_checkpoint,
    recover_aside,
    restore_aside,
    resume_settings,
    set_aside,
    write_config,
)
from lirl.runs.run_state import Run, RunState, best_kept
from lirl.runs.validation_maps import check_evaluation_worlds
from lirl.world.env import CoverageEnv


def build_run(
    config: RunConfig, out_dir: Path, resume: bool = False, overwrite: bool = False
) -> Run:
    """A fresh run in ``out_dir``, or (``resume``) its newest checkpoint that loads.

    A fresh run refuses a directory holding another run unless ``overwrite``
    (the files of a start that wrote no checkpoint are replaced); a resume refuses a
    ``config`` that differs from the saved one in anything but
    :data:`~lirl.runs.run_dir.RESUMABLE` settings, and a target at or below the
    step it resumes from. An overwritten run is set aside, not deleted: the new
    run's first checkpoint deletes it (:func:`~lirl.runs.run_state.save`), and a
    failure before that puts it back (:meth:`~lirl.runs.run_state.Run.release`).
    """
    out_dir = Path(out_dir)
    if resume:
        lock = claim_run_dir(out_dir)  # before reading what another process may be writing
    else:
        if asides(out_dir):  # an --overwrite killed before its first checkpoint: undo it
            with closing(claim_run_dir(out_dir)):  # (refused if another process holds it)
                recover_aside(out_dir)
        check_new_run(out_dir, overwrite)
        check_can_start(config)
        parts = _parts(config)  # a config or env that fails to build leaves no directory
        if config.init_from is not None:  # and neither do weights that do not fit
            load_initial_weights(parts.agent, config)
        lock = claim_run_dir(out_dir)
    aside = None
    try:
        recover_aside(out_dir)
        if resume:
            run = _resume(config, out_dir)
        else:
            # Again, now that the directory is held; only now is anything of it moved.
            if check_new_run(out_dir, overwrite):
                if holds_checkpoint(out_dir):
                    aside = set_aside(out_dir)  # deleted by the new run's first checkpoint
                else:
                    clear_run(out_dir)  # a failed start's files: not a run
            state = RunState.fresh(config)
            run = Run(config, out_dir, parts.agent, state, parts.buffer, parts.device, parts.mirror)
            run.replaced = aside
        run.lock = lock
        run.prior = _record_prior(run.config)
        write_config(out_dir, run.config)
    except BaseException:
        try:
            if aside is not None:
                restore_aside(out_dir, aside)
        finally:
            lock.close()
        raise
    return run


def check_can_start(config: RunConfig) -> None:
    """Everything a fresh run checks of its config before it writes anything, and what
    ``lirl train --dry-run`` checks: it trains, its evaluation maps load, its world starts."""
    check_trains(config)
    check_evaluation_worlds(config)
    check_world(config)


def check_world(config: RunConfig) -> None:
    """Refuse, before a run writes anything, a world that cannot start: a map that does not
    load, a start pose in a wall or outside the map, nothing reachable. One training env is
    built and reset, as its first episode would be."""
    env = make_training_env(config)
    try:
        env.reset(seed=config.seed)
    finally:
        env.close()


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
    """The newest checkpoint that loads, as a run to continue.

    A checkpoint whose files do not match its manifest is damaged for good: it is set
    aside as ``step_<N>.corrupt``, never loaded or counted among the kept ones again.
    """
    if not (out_dir / "checkpoints").is_dir():
        raise RunDirError(
            f"{out_dir}: no checkpoints to resume from; start the run again (a new start "
            "replaces a directory that holds no checkpoint)"
        )
    remove_stale_partials(out_dir)

    def restore(path: Path) -> Run:
        try:
            return _restore(path, wanted, out_dir)
        except CorruptCheckpointError as error:
            aside = set_aside_corrupt(path)
            raise CorruptCheckpointError(f"{error}; set aside as {aside.name}") from error

    run = restore_newest(out_dir, restore)[1]
    step, target = run.state.step, run.config.total_steps
    if target <= step:  # refused before anything is written
        raise RunDirError(
            f"{out_dir}: the run is at step {step} and the target is {target} steps: "
            f"nothing to train; resume it with a larger --steps (above {step})"
        )
    budget = run.config.total_seconds
    if budget is not None and run.state.seconds >= budget:
        raise RunDirError(
            f"{out_dir}: the run has trained {run.state.seconds:.0f} s and total_seconds is "
            f"{budget:g}: nothing to train; resume it with a larger total_seconds"
        )
    check_trains(run.config)
    check_evaluation_worlds(run.config)
    return run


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
    state.best_score = best_kept(out_dir, state.best_score)
    if buffer is not None:
        # The envs restart: their open episodes end here, as truncations.
        pending = buffer.truncate_pending()
        if hasattr(agent, "reset_noise"):
            agent.reset_noise(pending)
    return Run(
        config, out_dir, agent, state, buffer, device, mirror, last_checkpoint=path, changes=changes
    )
