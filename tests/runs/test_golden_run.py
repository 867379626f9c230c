"""Moving code changes no behaviour: the golden run trains to the same episodes and weights."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .golden_run import AGENTS, golden_run

GOLDEN = json.loads((Path(__file__).parent / "golden.json").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("agent", AGENTS)
def test_golden_run_is_reproduced_bit_for_bit(agent: str, tmp_path: Path) -> None:
    assert golden_run(agent, tmp_path) == GOLDEN[agent]
