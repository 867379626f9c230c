"""benchmarks/kept_runs.sh and finished_stamp.sh: issue 20's finished runs are kept to commit,
brought back on another machine, and not redone there; a run finished under other settings
is refused."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
STAMP = "train_seconds=1200 slice=600 eval_steps=3000 options=none"


def kept_runs(*args: Path | str) -> list[str]:
    argv = ["bash", str(BENCHMARKS / "kept_runs.sh"), *map(str, args)]
    return subprocess.run(argv, capture_output=True, text=True, check=True).stdout.splitlines()


def finished_loop_run(folder: Path, stamp: str = STAMP) -> None:
    """A §1 run that trained 1,200 s in two slices, each scored, with a run directory."""
    (folder / "run" / "checkpoints").mkdir(parents=True)
    (folder / "run" / "checkpoints" / "state.pt").write_text("big")
    (folder / "held-out").mkdir()
    (folder / "held-out" / "map.png").symlink_to(folder / "elsewhere.png")
    rows = ["train_seconds,env_steps,load1,finished_at", "600,1,2.0,x", "1200,2,2.0,x"]
    (folder / "slices.csv").write_text("\n".join(rows) + "\n")
    for at in (600, 1200):
        for mode in ("mean", "sampled"):
            (folder / f"eval_{at}_{mode}.json").write_text("{}")
    (folder / "finished").write_text(stamp + "\n")


def test_a_finished_run_is_kept_without_its_run_and_links(tmp_path: Path) -> None:
    root, keep = tmp_path / "loop", tmp_path / "kept"
    finished_loop_run(root / "default-s0")
    (root / "envs16-s0").mkdir()
    (root / "envs16-s0" / "slices.csv").write_text("train_seconds\n")  # under way
    assert kept_runs("keep", root, keep) == ["kept default-s0"]
    kept = sorted(str(p.relative_to(keep)) for p in keep.rglob("*") if p.is_file())
    assert kept == [f"default-s0/eval_{at}_{m}.json" for at in (1200, 600)
                    for m in ("mean", "sampled")] + ["default-s0/finished",
                                                     "default-s0/slices.csv"]  # fmt: skip


def test_a_kept_run_comes_back_over_an_unfinished_one_and_is_not_redone(tmp_path: Path) -> None:
    keep, root = tmp_path / "kept", tmp_path / "loop"
    finished_loop_run(keep / "default-s0")
    (root / "default-s0").mkdir(parents=True)
    (root / "default-s0" / "slices.csv").write_text("train_seconds\n600\n")  # a lost machine's
    finished_loop_run(root / "envs16-s0")
    assert kept_runs("restore", keep, root) == ["restored default-s0"]
    assert (root / "default-s0" / "slices.csv").read_text().count("\n") == 3
    assert kept_runs("restore", keep, root) == []  # finished here now: left alone
    # Nothing to train or score: with no lirl on the PATH, the run script only confirms it.
    maps = tmp_path / "maps"  # the held-out maps it links to, wherever ../shared is not
    maps.mkdir()
    for name in ("train_1_4", "train_2_7", "train_2_8", "train_3_6"):
        (maps / f"{name}.png").touch()
    loop = ["bash", str(BENCHMARKS / "loop_per_hour.sh"), "default", "0", "1200", str(root)]
    bare = {**os.environ, "PATH": "/usr/bin:/bin", "MAPS": str(maps)}
    done = subprocess.run(loop, env=bare, capture_output=True)
    assert done.returncode == 0, done.stderr
    assert (root / "default-s0" / "finished").read_text().strip() == STAMP


def test_a_run_finished_under_other_settings_is_refused(tmp_path: Path) -> None:
    root = tmp_path / "loop"
    finished_loop_run(root / "default-s0", stamp="train_seconds=60 slice=600 eval_steps=10")
    loop = ["bash", str(BENCHMARKS / "loop_per_hour.sh"), "default", "0", "1200", str(root)]
    done = subprocess.run(loop, capture_output=True, text=True)
    assert done.returncode == 2
    assert "finished with 'train_seconds=60 slice=600 eval_steps=10', not " in done.stderr
