"""A claim's verdict in words (holds, does not hold, inconclusive at this scale, with the
reason), how several outcomes combine, and the claim at equal env steps that Fig. 4 and
Table 3 both make."""

from __future__ import annotations

from typing import Any

from lirl.experiments.report.document import Report
from lirl.experiments.report.pooled import METRICS, MODES, Stat, change, compare, stat


def verdict(report: Report, claim: dict[str, Any], outcome: str, reason: str) -> None:
    """The claim's verdict and the numbers behind it; where it does not hold, the spec's
    ``caveat`` (why it might not, in words: what bears on it is measured elsewhere)."""
    word = VERDICTS[outcome]
    text = f"**Claim: {claim['text']}.** {word} at this scale: {reason}"
    if outcome != "holds" and "caveat" in claim:
        text += f" Why it might not (a reading, not a test): {claim['caveat']}"
    report.add(text, "")
    report.verdicts.append((report.section, claim["text"], word))


VERDICTS = {"holds": "Holds", "fails": "Does not hold", "inconclusive": "Inconclusive"}


def combine(outcomes: list[str]) -> str:
    if not outcomes or "inconclusive" in outcomes and "fails" not in outcomes:
        return "inconclusive"
    return "fails" if "fails" in outcomes else "holds"


SETTLED = {
    "holds": "intervals apart",
    "fails": "intervals apart, the other way",
    "inconclusive": "intervals overlap",
}


def settled(outcome: str, a: Stat, b: Stat) -> str:
    """Why a comparison came out as it did, in words."""
    return SETTLED[outcome] if min(a.n, b.n) >= 2 else "too few values to compare"


def claim_evaluated(report: Report, claim: dict[str, Any], world: str) -> None:
    """``agent`` beats ``against`` on an evaluated metric with the mean action and with
    sampled actions, both trained for the scale's env steps: a claim at equal steps."""
    metric = claim.get("metric", "coverage")
    label, better = METRICS[metric]
    absent = [a for a in (claim["agent"], claim["against"]) if not report.trials.of(a, world)]
    if absent:
        reason = f"no finished trial of {' or '.join(absent)} yet."
        verdict(report, claim, "inconclusive", reason)
        return
    outcomes, found = [], []
    for key in ("mean", "sampled"):
        a = stat(report.trials.pooled(claim["agent"], world, key), metric)
        b = stat(report.trials.pooled(claim["against"], world, key), metric)
        outcome = compare(a, b, better)
        outcomes.append(outcome)
        found.append(
            f"{MODES[key]} {a.text()} against {b.text()} ({change(a, b)}, {settled(outcome, a, b)})"
        )
    verdict(
        report,
        claim,
        combine(outcomes),
        f"{label} of {claim['agent']} against {claim['against']}: " + "; ".join(found) + ".",
    )
