"""Start a new run from a trained agent's weights (``RunConfig.init_from``): fine-tuning.

A user with a shipped or trained agent and maps of their own should not pay the
million steps it took to learn to drive again; SB3's ``load`` then ``learn`` on a
new env does the same. The new run keeps its own config (world, curriculum,
replay), so what changes is only where the networks start:

- a checkpoint or run directory gives the whole agent state: networks, target
  networks, optimiser moments and entropy temperature, so the critic that judged
  the actor comes along with it;
- ``pretrained:NAME`` gives the encoder and actor only (a shipped model holds no
  critic); the critics start fresh.

The replay buffer, step counter and curriculum stage start fresh either way: they
belong to the old run's worlds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lirl.agents.checkpoint import load_checkpoint, refused_unless_it_fits, restore_from
from lirl.agents.errors import CheckpointError
from lirl.agents.pretrained import PREFIX, pretrained_policy
from lirl.agents.sac import SAC


def load_initial_weights(agent: Any, agent_name: str, source: str) -> None:
    """Load ``source``'s weights into the fresh ``agent`` (a ``agent_name`` agent).

    An agent of another kind, or networks of another shape (another encoder, another
    observation), are refused in one line naming the source.
    """
    if source.startswith(PREFIX):
        if not isinstance(agent, SAC):
            raise ValueError(
                f"init_from {source}: a shipped model holds a SAC policy; "
                f"a {agent_name} agent cannot start from it"
            )
        saved_agent, policy = pretrained_policy(source.removeprefix(PREFIX))
        with refused_unless_it_fits(Path(source), f"the {saved_agent} policy"):
            agent.policy_modules().load_state_dict(policy)
        return
    path = Path(source)
    if not path.exists():
        raise ValueError(f"init_from {source}: no such checkpoint or run directory")
    checkpoint, state = restore_from(path, lambda p: load_checkpoint(p, with_buffer=False)[0])
    saved_kind = state.get("agent_name")
    if saved_kind != agent_name:
        raise CheckpointError(
            f"{checkpoint}: holds a {saved_kind} agent; a {agent_name} run cannot start from it"
        )
    with refused_unless_it_fits(checkpoint, f"the saved {saved_kind} state"):
        agent.load_state_dict(state["agent"])
