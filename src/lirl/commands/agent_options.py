"""What ``--agent`` takes, said once for every command that takes one (eval, demo, render).

Plain text only: building the parser must not import torch.
"""

from __future__ import annotations

LEARNED_AGENT_HELP = (
    "pretrained:NAME (a shipped model, see `lirl models`), a checkpoint, or a run directory "
    "(its newest good checkpoint; RUN/checkpoints/best: its best periodic evaluation, "
    "written from the run's first one on, every eval_every steps)"
)
AGENT_HELP = f"a planner (spiral-stc, ba-star, frontier, random), {LEARNED_AGENT_HELP}"
