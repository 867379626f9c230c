"""Table 3: each ablation against full LIRL on Map2, and the claims."""

from __future__ import annotations

from lirl.experiments.report.claims import claim_evaluated, combine, verdict
from lirl.experiments.report.document import Report, metric_rows
from lirl.experiments.report.pooled import change, compare, stat
from lirl.experiments.spec import WORLD_NAMES, Experiment


def write_section(report: Report, part: Experiment) -> None:
    trials = report.trials
    world = part.worlds[0]
    base = "lirl"
    report.add(f"## Table 3: ablations on {WORLD_NAMES[world]}", "")
    report.add(
        "Each variant against full LIRL with the mean action: the change of its pooled mean, "
        "per cent (the paper's in brackets), and of its coverage with sampled actions; below, "
        "each metric with its interval.",
        "",
    )
    report.add(
        "| variant | Δ time to 95 % | Δ collisions / min | Δ path efficiency | Δ coverage "
        "| Δ coverage, sampled |",
        "|---|---|---|---|---|---|",
    )
    full = trials.pooled(base, world, "mean")
    full_sampled = trials.pooled(base, world, "sampled")
    longer: dict[str, str] = {}
    for variant in part.variants:
        if variant == base:
            continue
        mine = trials.pooled(variant, world, "mean")
        if not mine or not full:
            continue
        paper = part.paper.get(world, {}).get(variant, {})
        cells = []
        for metric, key in (
            ("t95_min", "t95_change"),
            ("collisions_per_min", "collisions_change"),
            ("path_efficiency", "path_efficiency_change"),
            ("coverage", None),
        ):
            cell = change(stat(mine, metric), stat(full, metric))
            if key and key in paper:
                cell += f" [{paper[key]:+.1f} %]"
            cells.append(cell)
        sampled = trials.pooled(variant, world, "sampled")
        cells.append(change(stat(sampled, "coverage"), stat(full_sampled, "coverage")))
        longer[variant] = compare(stat(mine, "t95_min"), stat(full, "t95_min"), "higher")
        report.add(f"| {variant} | " + " | ".join(cells) + " |")
    report.add("")
    metric_rows(report, part, [world])
    for claim in part.claims:
        if claim["kind"] == "evaluated":
            claim_evaluated(report, claim, world)
            continue
        reached = stat(full, "t95_min").n
        listed = claim.get("ablations", list(longer))
        verdicts = [longer[v] for v in listed if v in longer]
        missing = len(listed) - len(verdicts)
        if reached == 0:
            why = "full LIRL does not reach 95 % coverage at this scale, so no time to 95 % is "
            verdict(report, claim, "inconclusive", why + "there to lengthen.")
            continue
        if missing:
            verdicts.append("inconclusive")
        verdict(
            report,
            claim,
            combine(verdicts),
            f"{verdicts.count('holds')} of {len(listed)} ablations take longer with intervals "
            f"apart; {missing} without finished trials.",
        )
