"""Fig. 4's colours: every agent its own within a row, LIRL and SAC alike in both rows."""

from __future__ import annotations

from lirl.experiments.report.fig4 import _row_colours


def test_each_row_has_distinct_colours_and_the_references_keep_theirs() -> None:
    paper = ["lirl", "sac", "mb-i", "ddpg", "ppo"]
    ours = ["lirl", "sac", *(f"ours-{i}" for i in range(12))]  # more than tab10 holds
    colours = _row_colours([paper, ours])
    for row in (paper, ours):
        assert len({colours[v] for v in row}) == len(row)
    assert colours["lirl"] != colours["sac"]
