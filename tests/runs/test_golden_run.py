"""Moving code changes no behaviour: the golden run trains to the same episodes and weights."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .golden_run import AGENTS, golden_run

RECORDED = json.loads((Path(__file__).parent / "golden.json").read_text())["recorded"]


@pytest.mark.slow
@pytest.mark.parametrize("agent", AGENTS)
def test_golden_run_is_reproduced_bit_for_bit(agent: str, tmp_path: Path) -> None:
    """Bit for bit as on one of the machines it was recorded on: floating point differs
    between CPUs (an AVX-512 EPYC and the first machine disagree from the first update),
    so each kind of machine has its record, taken at a commit before the change tested."""
    result = golden_run(agent, tmp_path)
    assert result in [entry[agent] for entry in RECORDED], (
        f"{agent}: {result} matches no record in golden.json; on a new kind of machine, "
        "record one at the last commit that passed: python -m tests.runs.golden_run"
    )
