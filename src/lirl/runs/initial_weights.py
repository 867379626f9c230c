"""Start a new run from a trained agent's weights (``RunConfig.init_from``): fine-tuning.

A user with a shipped or trained agent and maps of their own should not pay the
million steps it took to learn to drive again; SB3's ``load`` then ``learn`` on a
new env does the same. The new run keeps its own config (world, curriculum,
replay), so what changes is only where the networks start:

- a checkpoint or run directory gives the whole agent state: networks, target
  networks, optimiser moments and entropy temperature, so the critic that judged
  the actor comes along with it;
- ``pretrained:NAME`` gives the encoder and actor only (a shipped model holds no
  critic); the critics start fresh. A run that observes the stall clock
  (``world.observation.stall_clock``) from a model that did not gives that input a zero
  weight, so the policy starts as the model's and learns what the clock is worth.

The replay buffer, step counter and curriculum stage start fresh either way: they
belong to the old run's worlds. Settings that change what the weights compute but not
their shapes (``SHAPELESS_SETTINGS``) must match the source's, or a critic loads into
another function without a word: every fine-tune of the LayerNorm-critic rooms agent
into a plain critic collapsed within 50k steps before this was checked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from lirl.learners.config import SACConfig
from lirl.learners.sac import SAC
from lirl.runs.checkpoint import load_checkpoint, refused_unless_it_fits, restore_from
from lirl.runs.config import LIRL_AGENTS, RunConfig, config_from_dict, with_changes
from lirl.runs.errors import CheckpointError
from lirl.runs.pretrained import PREFIX, pretrained_policy
from lirl.world.config import path_value

# Run settings that change what saved weights compute without changing their shapes (the
# LayerNorm of the critics has no parameters), so a state-dict load cannot tell them apart.
SHAPELESS_SETTINGS = ("sac.critic_layer_norm",)


def source_settings(source: str) -> dict[str, Any]:
    """The ``SHAPELESS_SETTINGS`` of a checkpoint or run directory (none for a shipped
    model: it holds no critic), for a new run to take over."""
    if source.startswith(PREFIX):
        return {}
    checkpoint, state = _saved_state(source)
    saved = _saved_config(checkpoint, state)
    return {key: path_value(saved, key) for key in SHAPELESS_SETTINGS}


def with_source_settings(config: RunConfig) -> RunConfig:
    """A new run's config with the networks' settings its ``init_from`` weights come with.

    Prior data sets its own (LayerNorm critics); ``sac.initial_alpha`` goes only with a
    fresh α, so a checkpoint source, which brings its own, refuses one that was changed.
    """
    if config.init_from is None:
        return config
    fresh_alpha = config.init_from.startswith(PREFIX) or config.agent not in ("sac", *LIRL_AGENTS)
    if not fresh_alpha and config.sac.initial_alpha != SACConfig().initial_alpha:
        raise ValueError(
            f"sac.initial_alpha: init_from {config.init_from} brings its own α with the "
            "whole agent; sac.initial_alpha goes with a fresh run or pretrained:NAME"
        )
    if config.prior_data is not None:
        return config
    return with_changes(config, source_settings(config.init_from))


def load_initial_weights(agent: Any, config: RunConfig) -> None:
    """Load the weights of ``config.init_from`` into ``config``'s fresh ``agent``.

    An agent of another kind, networks of another shape (another encoder, another
    observation) or of another function (``SHAPELESS_SETTINGS``) are refused in one line
    naming the source.
    """
    agent_name, source = config.agent, config.init_from
    assert source is not None
    if source.startswith(PREFIX):
        if not isinstance(agent, SAC):
            raise ValueError(
                f"init_from {source}: a shipped model holds a SAC policy; "
                f"a {agent_name} agent cannot start from it"
            )
        saved_agent, policy = pretrained_policy(source.removeprefix(PREFIX))
        modules = agent.policy_modules()
        if getattr(modules["encoder"], "stall_clock", False):
            policy = _with_stall_clock_input(policy, modules.state_dict())
        with refused_unless_it_fits(Path(source), f"the {saved_agent} policy"):
            modules.load_state_dict(policy)
        return
    checkpoint, state = _saved_state(source)
    saved = _saved_config(checkpoint, state)
    for key in SHAPELESS_SETTINGS:
        theirs, ours = path_value(saved, key), path_value(config, key)
        if theirs != ours:
            raise CheckpointError(
                f"init_from {source}: it was trained with {key} = {theirs} and this run has "
                f"{ours}; the same weights would compute another function (lirl train "
                "takes the source's value when --init-from is given)"
            )
    saved_kind = state.get("agent_name")
    if saved_kind != agent_name:
        raise CheckpointError(
            f"{checkpoint}: holds a {saved_kind} agent; a {agent_name} run cannot start from it"
        )
    with refused_unless_it_fits(checkpoint, f"the saved {saved_kind} state"):
        agent.load_state_dict(state["agent"])


def _with_stall_clock_input(
    saved: dict[str, torch.Tensor], fresh: dict[str, torch.Tensor]
) -> dict[str, torch.Tensor]:
    """``saved`` with a zero column for the stall clock, the last input of ``fresh``'s lidar
    layer, where the saved layer reads one input fewer (a model trained without the clock);
    unchanged otherwise."""
    key = "encoder.lidar.0.weight"
    old, new = saved.get(key), fresh.get(key)
    if old is None or new is None or new.shape != (old.shape[0], old.shape[1] + 1):
        return saved
    return {**saved, key: torch.cat([old, old.new_zeros(old.shape[0], 1)], dim=1)}


def _saved_state(source: str) -> tuple[Path, dict[str, Any]]:
    path = Path(source)
    if not path.exists():
        raise ValueError(f"init_from {source}: no such checkpoint or run directory")
    return restore_from(path, lambda p: load_checkpoint(p, with_buffer=False)[0])


def _saved_config(checkpoint: Path, state: dict[str, Any]) -> RunConfig:
    with refused_unless_it_fits(checkpoint, "the saved config"):
        return config_from_dict(state["config"])
