"""Claim verdicts the report writes from trials' evaluation files (lirl.experiments.report)."""

from __future__ import annotations

import json
from pathlib import Path

from lirl.experiments.report import Report, Trials, _claim_evaluated

CLAIM = {
    "text": "A covers more than B",
    "kind": "evaluated",
    "metric": "coverage",
    "agent": "a",
    "against": "b",
}


def _experiment(out: Path, coverage: dict[tuple[str, str], list[float]]) -> Trials:
    """An experiment folder of one trial per agent, its episodes' coverage per action mode."""
    agents = sorted({agent for agent, _ in coverage})
    for agent in agents:
        folder = out / "trials" / agent
        folder.mkdir(parents=True)
        result = {"id": agent, "variant": agent, "world": "warehouse"}
        (folder / "result.json").write_text(json.dumps(result))
        for (owner, mode), values in coverage.items():
            if owner == agent:
                episodes = [{"coverage": v} for v in values]
                (folder / f"eval_{mode}.json").write_text(json.dumps({"episodes": episodes}))
    manifest = {"experiment": "fig4", "scale": "small", "trials": agents}
    (out / "experiment.json").write_text(json.dumps(manifest))
    return Trials(out)


def _verdict(trials: Trials) -> str:
    report = Report(trials, trials.out / "figures")
    _claim_evaluated(report, CLAIM, "warehouse")
    return report.markdown()


def test_an_equal_steps_claim_holds_only_where_both_action_modes_are_apart(tmp_path: Path) -> None:
    apart = {
        ("a", "mean"): [80, 82, 84],
        ("b", "mean"): [40, 42, 44],
        ("a", "sampled"): [90, 91, 92],
        ("b", "sampled"): [60, 61, 62],
    }
    assert "Holds at this scale" in _verdict(_experiment(tmp_path / "apart", apart))
    overlapping = {**apart, ("b", "sampled"): [85, 91, 97]}
    text = _verdict(_experiment(tmp_path / "overlap", overlapping))
    assert "Inconclusive at this scale" in text
    assert "mean action 82.0 ± 5.0 against 42.0 ± 5.0 (+95.2 %, intervals apart)" in text
    reversed_ = {**apart, ("a", "sampled"): [10, 11, 12]}
    assert "Does not hold at this scale" in _verdict(_experiment(tmp_path / "rev", reversed_))


def test_an_equal_steps_claim_without_the_other_agents_trials_is_inconclusive(
    tmp_path: Path,
) -> None:
    text = _verdict(_experiment(tmp_path, {("a", "mean"): [80, 82], ("a", "sampled"): [90, 91]}))
    assert "Inconclusive at this scale" in text and "too few values to compare" in text
