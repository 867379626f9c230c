"""Claim verdicts the report writes from trials' evaluation files (lirl.experiments.report)."""

from __future__ import annotations

import json
from pathlib import Path

from lirl.experiments.manifest import record_run
from lirl.experiments.report.claims import claim_evaluated
from lirl.experiments.report.document import Report
from lirl.experiments.report.pooled import Trials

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
    record_run(out, "fig4", "small", None, agents)
    return Trials(out)


def _verdict(trials: Trials) -> str:
    report = Report(trials, trials.out / "figures")
    claim_evaluated(report, CLAIM, "warehouse")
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


def test_each_verdict_is_kept_for_the_summary_with_its_part(tmp_path: Path) -> None:
    trials = _experiment(tmp_path, {("a", "mean"): [80, 82], ("a", "sampled"): [90, 91]})
    report = Report(trials, tmp_path / "figures")
    report.section = "Fig. 4"
    claim_evaluated(report, CLAIM, "warehouse")
    assert report.verdicts == [("Fig. 4", "A covers more than B", "Inconclusive")]


def test_an_equal_steps_claim_without_the_other_agents_trials_is_inconclusive(
    tmp_path: Path,
) -> None:
    text = _verdict(_experiment(tmp_path, {("a", "mean"): [80, 82], ("a", "sampled"): [90, 91]}))
    assert "Inconclusive at this scale: no finished trial of b yet." in text


def test_an_equal_steps_claim_with_one_value_a_side_is_not_settled(tmp_path: Path) -> None:
    one_each = {("a", m): [80.0] for m in ("mean", "sampled")}
    one_each |= {("b", m): [10.0] for m in ("mean", "sampled")}
    text = _verdict(_experiment(tmp_path, one_each))
    assert "Inconclusive at this scale" in text and "too few values to compare" in text


def test_table3_reads_each_ablation_at_equal_steps_in_both_action_modes(tmp_path: Path) -> None:
    from lirl.experiments.report import table3
    from lirl.experiments.spec import load_experiment

    coverage = {("lirl", "mean"): [40, 42, 44], ("lirl", "sampled"): [80, 81, 82]}
    coverage |= {("no-maer", "mean"): [20, 21, 22], ("no-maer", "sampled"): [60, 61, 62]}
    trials = _experiment(tmp_path, coverage)
    report = Report(trials, tmp_path / "figures")
    table3.write_section(report, load_experiment("table3"))
    text = report.markdown()
    assert "| no-maer | n/a [+16.5 %] | n/a [+71.4 %] | n/a | -50.0 % | -24.7 % |" in text
    assert "covers more than LIRL without MAER.** Holds at this scale" in text
    assert "without MSPL.** Inconclusive at this scale: no finished trial of no-mspl yet." in text


def test_a_claim_that_does_not_hold_carries_its_caveat_and_one_that_holds_does_not(
    tmp_path: Path,
) -> None:
    claim = {**CLAIM, "caveat": "the model is young."}
    apart = {("a", m): [80, 82, 84] for m in ("mean", "sampled")}
    apart |= {("b", m): [40, 42, 44] for m in ("mean", "sampled")}
    for name, coverage, shown in (
        ("holds", apart, False),
        ("fails", {**apart, ("a", "sampled"): [10, 11, 12]}, True),
    ):
        report = Report(_experiment(tmp_path / name, coverage), tmp_path / "figures")
        claim_evaluated(report, claim, "warehouse")
        assert (
            "Why it might not (a reading, not a test): the model is young." in report.markdown()
        ) == shown


def test_a_best_claim_is_checked_in_both_action_modes(tmp_path: Path) -> None:
    from lirl.experiments.report.table2 import _claim_best
    from lirl.experiments.spec import Experiment

    claim = {"text": "A beats everyone", "kind": "best", "agent": "a"}
    part = Experiment(
        name="table2",
        title="",
        worlds=("warehouse",),
        variants={"a": {}, "b": {}},
        claims=(claim,),
    )
    ahead_in_mean_only = {
        ("a", "mean"): [80, 82, 84],
        ("b", "mean"): [40, 42, 44],
        ("a", "sampled"): [60, 61, 62],
        ("b", "sampled"): [90, 91, 92],
    }
    report = Report(_experiment(tmp_path, ahead_in_mean_only), tmp_path / "figures")
    _claim_best(report, part, claim)
    text = report.markdown()
    assert "Does not hold at this scale: 1 comparison goes against it: " in text
    assert "b on Map2 (coverage %, sampled actions)." in text


def test_a_planner_beating_the_claims_agent_names_the_agents_action_mode(
    tmp_path: Path,
) -> None:
    from lirl.experiments.report.table2 import _claim_best
    from lirl.experiments.spec import Experiment

    claim = {"text": "A beats everyone", "kind": "best", "agent": "a"}
    part = Experiment(
        name="table2", title="", worlds=("warehouse",), variants={"a": {}}, planners=("p",),
        claims=(claim,),
    )  # fmt: skip
    coverage = {("a", "mean"): [95, 96, 97], ("a", "sampled"): [60, 61, 62]}
    coverage |= {("p", "planner"): [80, 81, 82]}
    report = Report(_experiment(tmp_path, coverage), tmp_path / "figures")
    _claim_best(report, part, claim)
    assert "p on Map2 (coverage %, against a's sampled actions)." in report.markdown()


def _fig5_trial(
    out: Path, agent: str, minutes: list[float], kept: float, sampled: list[float] | None = None
) -> None:
    """A trial whose episodes ran ``minutes`` long with the changes (``sampled``: its sampled
    episodes', if other), one at 15 simulated minutes; covering ``kept`` of what they cover
    without them."""
    folder = out / "trials" / agent
    folder.mkdir(parents=True)
    change = {"time": 900.0, "kind": "add", "shape": "disc", "geometry": [1.0, 1.0, 0.5]}
    result = {"id": agent, "variant": agent, "world": "outdoor", "protocol": {"changes": [change]}}
    (folder / "result.json").write_text(json.dumps(result))
    for mode, lengths in (("mean", minutes), ("sampled", sampled or minutes)):
        for suffix, share in (("", 1.0), ("_changed", kept)):
            episodes = [
                {"coverage": 50.0 * share + i, "sim_time_min": m, "curve": [[0, 0], [m, 0.5]]}
                for i, m in enumerate(lengths)
            ]
            (folder / f"eval_{mode}{suffix}.json").write_text(json.dumps({"episodes": episodes}))


def _fig5_text(
    out: Path, lirl_minutes: list[float], sac_minutes: list[float], **lirl: list[float]
) -> str:
    """Fig. 5's section for LIRL keeping all its coverage and SAC keeping 80 % of it."""
    from lirl.experiments.report import fig5
    from lirl.experiments.spec import load_experiment

    _fig5_trial(out, "lirl", lirl_minutes, kept=1.0, **lirl)
    _fig5_trial(out, "sac", sac_minutes, kept=0.8)
    record_run(out, "fig5", "small", None, ["lirl", "sac"])
    report = Report(Trials(out), out / "figures")
    fig5.write_section(report, load_experiment("fig5"))
    return report.markdown()


def test_fig5_counts_only_the_episodes_that_met_a_change(tmp_path: Path) -> None:
    text = _fig5_text(tmp_path, [5.0, 8.0, 12.0], [40.0, 60.0, 60.0])  # LIRL stalls before 15
    assert "| lirl | mean action | 51.0 ± 2.5 | 51.0 ± 2.5 | 0 of 3 | n/a | 97.2 |" in text
    assert "| sac | mean action |" in text and "| 3 of 3 |" in text
    assert (
        "Inconclusive at this scale: mean action: no episode of lirl met a change (each ended "
        "before the first, at 15.0 min); sampled actions: no episode of lirl" in text
    )


def test_fig5_compares_what_two_agents_kept_in_each_action_mode(tmp_path: Path) -> None:
    text = _fig5_text(tmp_path / "both", [30.0, 40.0, 60.0], [40.0, 60.0, 60.0])
    assert "**Claim: LIRL keeps more of its performance" in text
    assert "Holds at this scale: mean action: lirl keeps 100.0 ± 0.0 %, sac 80." in text
    assert "(episodes that met a change: 3, 3; intervals apart); sampled actions:" in text
    # Met with sampled actions only: that mode is compared, the claim is not settled.
    text = _fig5_text(
        tmp_path / "sampled", [5.0, 8.0, 12.0], [40.0, 60.0, 60.0], sampled=[30.0, 40.0, 60.0]
    )
    assert "Inconclusive at this scale: mean action: no episode of lirl met a change" in text
    assert "sampled actions: lirl keeps 100.0 ± 0.0 %" in text


def test_a_single_value_is_shown_without_an_interval() -> None:
    from lirl.experiments.report.pooled import Stat

    assert Stat.of([42.5]).text() == "42.5 (no interval)"
    assert Stat.of([42.5, None, None]).text() == "42.5 (1 of 3, no interval)"
    assert Stat.of([40.0, 42.0, 44.0]).text() == "42.0 ± 5.0"
    assert Stat.of([None, None]).text() == "not reached (0 of 2)"
