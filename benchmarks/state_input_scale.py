"""How large each part of a SAC-based agent's state is, and how much each drives its critic.

LIRL's state s_t = [φ(o_t); P m_t; z_t, u_t] is the concatenation of parts trained by
different losses (φ and P by the critic, z_t by the world model's ELBO), and nothing puts
them on one scale. For each run (its newest checkpoint) this drives the policy's mean
action in the run's own world for ``--steps`` steps and prints, per part of the critic's
input (the state, then the action): its mean row norm over the visited states, and the
root mean square of its contribution to the first critic layer's pre-activation, over the
states, the layer's units and the ensemble's members. A part whose contribution dwarfs
φ's is what the critic mostly fits.

    python benchmarks/state_input_scale.py runs/exp/small/trials/lirl-office-s0/run \\
        runs/exp/small/trials/sac-office-s0/run --steps 500
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from lirl.learners.lirl.state_encoder import state_blocks
from lirl.learners.observation_encoder import to_tensor
from lirl.learners.sac import SAC
from lirl.learners.vector_env import scale_action
from lirl.runs.factory import make_env
from lirl.runs.policy_controller import batch_of_one, load_agent_checkpoint


def visited_states(run: Path, steps: int, seed: int) -> tuple[SAC, torch.Tensor, torch.Tensor]:
    """The run's SAC core, and the states and mean actions of ``steps`` steps of its policy."""
    loaded = load_agent_checkpoint(run)
    sac = getattr(loaded.agent, "sac", loaded.agent)
    if not isinstance(sac, SAC):
        raise SystemExit(f"{run}: a {type(sac).__name__} agent; this probe reads SAC's critic")
    env = make_env(loaded.config)
    observation, _ = env.reset(seed=seed)
    states, actions = [], []
    with torch.no_grad():
        for _ in range(steps):
            state = sac.encoder(to_tensor(batch_of_one(observation), sac.device))
            action = sac.actor.deterministic(state)
            states.append(state)
            actions.append(action)
            observation, _, terminated, truncated, _ = env.step(
                scale_action(action[0].cpu().numpy(), env.action_space)
            )
            if terminated or truncated:
                observation, _ = env.reset()
    env.close()
    return sac, torch.cat(states), torch.cat(actions)


def block_scales(sac: SAC, states: torch.Tensor, actions: torch.Tensor) -> dict[str, tuple]:
    """Per part: (mean row norm, rms contribution to the first critic layer)."""
    inputs = torch.cat([states, actions], dim=1)
    first = sac.critic.weights[0].detach()  # (members, inputs, units)
    blocks = [*state_blocks(sac.encoder), ("action", actions.shape[1])]
    scales, start = {}, 0
    for name, width in blocks:
        part = inputs[:, start : start + width]
        contribution = torch.einsum("bi,miu->mbu", part, first[:, start : start + width])
        scales[name] = (float(part.norm(dim=1).mean()), float(contribution.pow(2).mean().sqrt()))
        start += width
    assert start == inputs.shape[1], "the blocks do not add up to the critic's input"
    return scales


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories or checkpoints")
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    print("| run | part | mean row norm | rms contribution to critic layer 1 |")
    print("|---|---|---|---|")
    for run in args.runs:
        sac, states, actions = visited_states(run, args.steps, args.seed)
        for name, (norm, contribution) in block_scales(sac, states, actions).items():
            print(f"| {run} | {name} | {norm:.2f} | {contribution:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
