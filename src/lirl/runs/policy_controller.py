"""A trained policy as a controller the evaluation harness can drive.

:func:`load_policy_controller` rebuilds the encoder and actor of a checkpoint
(from its saved config and the env's spaces) and acts deterministically: the
mean action of SAC and PPO, μ(s) of DDPG, no exploration noise. A stochastic
controller samples as in training instead (SB3's ``deterministic=False``), seeded
per episode so an evaluation repeats exactly.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from lirl.evaluation.escape_rules import StallEscape, StuckEscape
from lirl.learners.vector_env import scale_action
from lirl.runs.checkpoint import MANIFEST, load_checkpoint, refused_unless_it_fits, restore_from
from lirl.runs.config import RunConfig, config_from_dict
from lirl.runs.device import resolve_device
from lirl.runs.factory import Agent, make_agent, make_env
from lirl.world.config import EnvConfig
from lirl.world.overrides import matching_preset


class PolicyController:
    """``reset(env)`` / ``act(observation, info)``: the evaluation harness's Controller.

    Given the ``observation_space`` the policy was trained on, ``reset`` refuses
    an env that observes something else (a Pendulum policy on the office)
    instead of failing deep inside the encoder, and says which ``--preset`` to run
    it with: for a shipped model the one its card names for that world
    (``recommended_presets``, by scenario), else ``trained_preset``, the one that gives
    the world it was trained in. ``checkpoint`` and ``checkpoint_step`` say what
    was loaded (a run directory resolves to one of its checkpoints).
    """

    def __init__(
        self,
        agent: Agent,
        action_space: gym.spaces.Box,
        deterministic: bool = True,
        observation_space: gym.Space[Any] | None = None,
        trained_on: str = "its training env",
        seed: int | None = None,
        *,
        trained_preset: str | None = None,
        recommended_presets: Mapping[str, str] | None = None,
        checkpoint: str | None = None,
        checkpoint_step: int | None = None,
        stall_clock: float | None = None,
    ):
        self.agent = agent
        self.stall_clock = stall_clock  # the world.observation.stall_clock it observes
        self.action_space = action_space
        self.deterministic = deterministic
        self.observation_space = observation_space
        self.trained_on = trained_on
        self.seed = seed
        self.trained_preset = trained_preset
        self.recommended_presets = dict(recommended_presets or {})
        self.checkpoint = checkpoint
        self.checkpoint_step = checkpoint_step
        self.escape: StuckEscape | None = None  # lirl eval --escape-when-stuck N
        self.stall: StallEscape | None = None  # lirl eval --sample-when-stalled N

    def rule_counts(self) -> dict[str, int]:
        """What the escape rules did this episode: half turns and sampled steps."""
        counts = {}
        if self.escape is not None:
            counts["escapes"] = self.escape.escapes
        if self.stall is not None:
            counts["stall_sampled_steps"] = self.stall.sampled_steps
        return counts

    def reset(self, env: Any) -> None:
        # A memoryless policy: nothing to reset but the sampling seed (and the escape
        # rules' counters), only the env to check.
        samples = not self.deterministic or self.stall is not None
        if samples and self.seed is not None:
            torch.manual_seed(self.seed)
        if self.escape is not None:
            self.escape.reset(env)
        if self.stall is not None:
            self.stall.reset()
        if self.observation_space is not None and env.observation_space != self.observation_space:
            raise ValueError(
                f"the checkpoint's observation space {self.observation_space} does not match "
                f"this env's {env.observation_space}; it was trained on {self.trained_on}"
                + self.preset_advice(env)
            )

    def preset_advice(self, env: Any) -> str:
        """``; run it with --preset X`` for ``env``'s world, or "" where no preset helps."""
        world = getattr(getattr(env, "unwrapped", env), "config", None)
        scenario = getattr(world, "scenario", None)
        if isinstance(scenario, str) and scenario in self.recommended_presets:
            where = "map files" if scenario == "mapfile" else f"the {scenario}"
            preset = self.recommended_presets[scenario]
            return f"; run it with --preset {preset} (its model card's preset for {where})"
        if self.recommended_presets:
            named = ", ".join(
                f"--preset {p} for {w}" for w, p in sorted(self.recommended_presets.items())
            )
            return f"; its model card names no preset for {scenario or 'this world'} ({named})"
        return (
            "" if self.trained_preset is None else f"; run it with --preset {self.trained_preset}"
        )

    def act(self, observation: Any, info: dict[str, Any] | None = None) -> np.ndarray:
        if self.escape is not None:
            turn = self.escape.override(info)
            if turn is not None:
                return scale_action(turn, self.action_space)
        deterministic = self.deterministic and not (self.stall and self.stall.sample_now(info))
        batched = batch_of_one(observation)
        action = self.agent.act(batched, deterministic=deterministic)[0]
        return scale_action(action, self.action_space)


def batch_of_one(observation: Any) -> Any:
    """One observation as a batch of one, the shape agents act on."""
    if isinstance(observation, dict):
        return {k: np.asarray(v)[None] for k, v in observation.items()}
    return np.asarray(observation)[None]


def load_agent(path: str | Path, device: str = "cpu") -> tuple[Agent, RunConfig]:
    """The agent of a checkpoint (or of a run directory's newest good checkpoint) on
    ``device``, whichever device it was trained on; one observation at a time acts
    fastest on the CPU, hence the default."""
    loaded = load_agent_checkpoint(path, device)
    return loaded.agent, loaded.config


@dataclass(frozen=True)
class LoadedAgent:
    """An agent rebuilt from a checkpoint, with the checkpoint it came from and its step."""

    agent: Agent
    config: RunConfig
    checkpoint: Path
    step: int | None


def load_agent_checkpoint(path: str | Path, device: str = "cpu") -> LoadedAgent:
    """:func:`load_agent`, saying which checkpoint a run directory resolved to (and its step)."""
    checkpoint, (agent, config, step) = restore_from(
        Path(path), lambda candidate: _restore_with_step(candidate, device)
    )
    return LoadedAgent(agent, config, checkpoint, step)


def _saved_step(path: Path, state: dict[str, Any]) -> int | None:
    """The env step a checkpoint was saved at: its run state's, else its manifest's."""
    run = state.get("run")
    if isinstance(run, dict) and isinstance(run.get("step"), int):
        return int(run["step"])
    try:
        step = json.loads((path / MANIFEST).read_text()).get("step")
    except (OSError, ValueError, AttributeError):
        return None
    return step if isinstance(step, int) else None


def _restore_with_step(path: Path, device: str) -> tuple[Agent, RunConfig, int | None]:
    state, _ = load_checkpoint(path, with_buffer=False)
    config = _config_of(path, state)
    step = _saved_step(path, state)
    env = make_env(config)
    try:
        agent = make_agent(config, env.observation_space, env.action_space, resolve_device(device))
    finally:
        env.close()
    with refused_unless_it_fits(path, f"the saved {config.agent} state"):
        agent.load_state_dict(state["agent"])
    return agent, config, step


def _config_of(path: Path, state: dict[str, Any]) -> RunConfig:
    with refused_unless_it_fits(path, "the saved config"):
        return config_from_dict(state["config"])


def saved_run_config(path: str | Path) -> RunConfig:
    """The run config of a checkpoint (or of a run directory's newest good one), without
    building its agent: what a caller needs to rebuild the world it was trained in."""

    def read(checkpoint: Path) -> RunConfig:
        return _config_of(checkpoint, load_checkpoint(checkpoint, with_buffer=False)[0])

    return restore_from(Path(path), read)[1]


def training_world(config: RunConfig) -> str:
    """Where ``config`` trained, with the sensor its observations depend on and the preset
    that gives it, so a refused env says what to run the policy with."""
    text, preset = described_training_world(config)
    return text if preset is None else f"{text}; run it with --preset {preset}"


def described_training_world(config: RunConfig) -> tuple[str, str | None]:
    """Where ``config`` trained, with the sensor its observations depend on, and the
    preset that gives that world (None where none does)."""
    world = _training_world(config)
    if world is None:
        return config.env_id, None
    text = (
        f"{config.env_id} with cells of {world.cell_size:g} m and a "
        f"{world.lidar.observed_beams}-ray lidar to {world.lidar.max_range:g} m"
    )
    clock = world.observation.stall_clock
    if clock is not None:
        text += f", observing a stall clock of {clock:g} s"
    return text, matching_preset(world)


def _training_world(config: RunConfig) -> EnvConfig | None:
    """The coverage world ``config`` trained in, as saved (None for another env)."""
    saved = config.env_kwargs.get("config")
    if not isinstance(saved, dict) or "lidar" not in saved:
        return None
    return EnvConfig.from_dict(saved)


def observed_stall_clock(config: RunConfig) -> float | None:
    """The ``world.observation.stall_clock`` a run's policy observes (None: no clock)."""
    world = _training_world(config)
    return None if world is None else world.observation.stall_clock


def as_observed_by(world: EnvConfig, clock: float | None) -> EnvConfig:
    """``world`` with the stall clock a policy observes (``clock`` seconds; None: none). The
    clock reads the episode and changes nothing in it, so a policy trained with it is scored
    in any world as given; a world that names another clock is refused."""
    if clock is None or world.observation.stall_clock == clock:
        return world
    if world.observation.stall_clock is not None:
        raise ValueError(
            f"observation.stall_clock = {world.observation.stall_clock:g}, but the policy "
            f"observes a clock of {clock:g} s: leave it unset or set it to {clock:g}"
        )
    return replace(world, observation=replace(world.observation, stall_clock=clock))


def load_policy_controller(
    path: str | Path, deterministic: bool = True, seed: int | None = None
) -> PolicyController:
    """A controller for the checkpoint at ``path`` (sampling from ``seed`` if stochastic)."""
    torch.set_num_threads(1)
    loaded = load_agent_checkpoint(path)
    env = make_env(loaded.config)
    env.close()
    assert isinstance(env.action_space, gym.spaces.Box)
    trained_on, preset = described_training_world(loaded.config)
    return PolicyController(
        loaded.agent,
        env.action_space,
        deterministic=deterministic,
        observation_space=env.observation_space,
        trained_on=trained_on,
        seed=seed,
        trained_preset=preset,
        checkpoint=str(loaded.checkpoint),
        checkpoint_step=loaded.step,
        stall_clock=observed_stall_clock(loaded.config),
    )
