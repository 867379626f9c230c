"""Learning curves read what training wrote and plot it against planner baselines."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import main
from lirl.experiments.learning_curve import (
    Curve,
    group_mean,
    parse_run_argument,
    plot,
    read_baseline,
    read_run,
    smoothed,
    x_values,
)


def write_run(directory: Path) -> Path:
    directory.mkdir()
    rows = ["step,episode,return,coverage", "600,1,3.5,0.10", "1200,2,7.0,", "1800,3,9.1,0.30"]
    (directory / "episodes.csv").write_text("\n".join(rows) + "\n")
    return directory


def test_trailing_mean_of_the_last_episodes() -> None:
    values = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(smoothed(values, 2), [1.0, 1.5, 2.5, 3.5])


def test_run_keeps_episodes_that_report_coverage_in_percent(tmp_path: Path) -> None:
    curve = read_run(write_run(tmp_path / "sac"))
    np.testing.assert_allclose(curve.steps, [600, 1800])
    np.testing.assert_allclose(curve.coverage_pct, [10.0, 30.0])


def test_missing_run_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="episodes.csv"):
        read_run(tmp_path / "nothing")


def test_cli_writes_the_figure(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = write_run(tmp_path / "sac")
    baseline = tmp_path / "stc.json"
    summary = {"coverage": {"mean": 95.0}}
    baseline.write_text(json.dumps({"config": {"agent": "spiral-stc"}, "summary": summary}))
    assert read_baseline(baseline) == ("spiral-stc", 95.0)
    out = tmp_path / "curve.png"
    code = main(
        ["plot", "curve", "--run", str(run), "--baseline", str(baseline), "--out", str(out)]
    )
    assert code == 0 and out.stat().st_size > 0
    assert "2 episodes" in capsys.readouterr().out


def write_timed_run(directory: Path, coverages: list[float], every: int) -> Path:
    directory.mkdir()
    rows = ["step,episode,return,coverage,stage,seconds"]
    rows += [
        f"{every * (i + 1)},{i + 1},0,{c},0,{360.0 * (i + 1)}" for i, c in enumerate(coverages)
    ]
    (directory / "episodes.csv").write_text("\n".join(rows) + "\n")
    return directory


def test_seeds_average_their_trailing_means_at_the_same_step() -> None:
    a = Curve("sac", np.array([100.0, 200.0]), np.array([10.0, 30.0]), np.array([0.1, 0.2]))
    b = Curve("sac", np.array([150.0, 250.0]), np.array([50.0, 70.0]), np.array([0.1, 0.2]))
    grid, mean, low, high = group_mean([a, b], "steps", window=1, points=3)
    np.testing.assert_allclose(grid, [150.0, 175.0, 200.0])  # where both runs have a value
    np.testing.assert_allclose(mean, [30.0, 30.0, 40.0])  # (10+50)/2, then (30+50)/2
    np.testing.assert_allclose(low, [10.0, 10.0, 30.0])
    np.testing.assert_allclose(high, [50.0, 50.0, 50.0])


def test_wall_clock_axis_reads_seconds_and_refuses_an_untimed_run(tmp_path: Path) -> None:
    timed = read_run(write_timed_run(tmp_path / "t", [0.2, 0.4], 500))
    np.testing.assert_allclose(x_values(timed, "hours"), [0.1, 0.2])
    untimed = read_run(write_run(tmp_path / "u"))
    with pytest.raises(ValueError, match="without wall-clock"):
        x_values(untimed, "hours")
    assert parse_run_argument("lirl=runs/a") == ("lirl", Path("runs/a"))
    assert parse_run_argument("runs/a") == (None, Path("runs/a"))


def test_cli_plots_seed_groups_against_hours(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = [write_timed_run(tmp_path / f"s{i}", [0.1 * i, 0.2 * i, 0.3 * i], 400) for i in (1, 2)]
    out = tmp_path / "curve.png"
    argv = ["plot", "curve", "--x", "hours", "--window", "1", "--out", str(out)]
    assert main([*argv, "--run", f"sac={runs[0]}", "--run", f"sac={runs[1]}"]) == 0
    printed = capsys.readouterr().out
    assert "30.0 %" in printed and "60.0 %" in printed and "mean 45.0 ± 15.0 %" in printed
    assert out.stat().st_size > 0


@pytest.mark.parametrize(
    "rows",
    [["step,episode,return,coverage,stage,seconds"], ["step,episode,return,coverage", "200,1,-3,"]],
    ids=["no episode yet", "episodes without coverage"],
)
def test_a_run_without_a_finished_coverage_episode_is_refused_and_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], rows: list[str]
) -> None:
    run = tmp_path / "young"
    run.mkdir()
    (run / "episodes.csv").write_text("\n".join(rows) + "\n")
    out = tmp_path / "curve.png"
    assert main(["plot", "curve", "--run", str(run), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{run}: no finished episode with a coverage yet" in err
    assert err.count("\n") == 1 and not out.exists()
    with pytest.raises(ValueError, match="no finished episode"):
        plot([read_run(run)], [], out)
    assert not out.exists()
