"""benchmarks/loop_per_hour_keep.sh, which keeps issue 20 §1's finished runs to commit."""

from __future__ import annotations

import subprocess
from pathlib import Path

KEEP = Path(__file__).resolve().parents[1] / "benchmarks" / "loop_per_hour_keep.sh"


def write_run(folder: Path, slice_ends: list[int], scored: list[int]) -> None:
    folder.mkdir(parents=True)
    rows = ["train_seconds,env_steps,load1,finished_at"]
    rows += [f"{at},{at * 10},2.0,2026-12-22T10:00:00" for at in slice_ends]
    (folder / "slices.csv").write_text("\n".join(rows) + "\n")
    for at in scored:
        for mode in ("mean", "sampled"):
            (folder / f"eval_{at}_{mode}.json").write_text("{}")
    (folder / "run").mkdir()  # checkpoints: never kept


def test_only_runs_that_trained_the_budget_and_scored_every_slice_are_kept(
    tmp_path: Path,
) -> None:
    root, keep = tmp_path / "loop", tmp_path / "kept"
    write_run(root / "default-s0", [600, 1200], [600, 1200])
    write_run(root / "envs16-s0", [600, 1200], [600])  # its last slice not scored yet
    write_run(root / "envs32c-s0", [600], [600])  # half its budget
    write_run(root / "default-s1", [], [])  # not started
    done = subprocess.run(
        ["bash", str(KEEP), str(root), "1200", str(keep)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout.splitlines() == ["kept default-s0"]
    assert [p.name for p in keep.iterdir()] == ["default-s0"]
    assert sorted(p.name for p in (keep / "default-s0").iterdir()) == [
        "eval_1200_mean.json",
        "eval_1200_sampled.json",
        "eval_600_mean.json",
        "eval_600_sampled.json",
        "slices.csv",
    ]
