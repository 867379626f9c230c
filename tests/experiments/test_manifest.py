"""A folder's manifest names every experiment run into it (lirl.experiments.manifest)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lirl.experiments.manifest import FILE, read_manifest, record_run
from lirl.experiments.report import write_report
from lirl.experiments.spec import load_experiment, load_experiments


def _finished(out: Path, trial_id: str, variant: str) -> None:
    """A finished trial's result, training episodes and evaluations, as `run_trial` leaves them."""
    folder = out / "trials" / trial_id
    folder.mkdir(parents=True)
    result = {"id": trial_id, "variant": variant, "world": "warehouse", "seed": 0}
    (folder / "result.json").write_text(json.dumps(result))
    episode = {"coverage": 80.0, "end": "stalled", "t95_min": None, "path_efficiency": 1.0,
               "collisions_per_min": 0.5, "curve": [[0.0, 0.0], [1.0, 0.8]]}  # fmt: skip
    (folder / "run").mkdir()
    (folder / "run" / "episodes.csv").write_text("step,episode,coverage,seconds\n900,1,0.4,60\n")
    for mode in ("mean", "sampled"):
        (folder / f"eval_{mode}.json").write_text(json.dumps({"episodes": [episode] * 2}))


def test_a_later_experiment_in_the_same_folder_keeps_the_earlier_in_the_report(
    tmp_path: Path,
) -> None:
    record_run(tmp_path, "fig4", "small", None, ["sac-warehouse-s0"])
    record_run(tmp_path, "table3", "small", 2, ["no-maer-warehouse-s0"])
    manifest = read_manifest(tmp_path)
    assert list(manifest.experiments) == ["fig4", "table3"]
    assert manifest.trials == ["sac-warehouse-s0", "no-maer-warehouse-s0"]
    assert [r["experiment"] for r in manifest.runs] == ["fig4", "table3"]
    _finished(tmp_path, "sac-warehouse-s0", "sac")
    _finished(tmp_path, "no-maer-warehouse-s0", "no-maer")
    write_report(tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert text.startswith("# The paper's experiments: Fig. 4, Table 3")
    assert "## Fig. 4" in text and "## Table 3" in text and "## Table 2" not in text
    assert "2 of 2 trials finished" in text
    assert "| no-maer | sampled actions |" in text and "| 2 stalled |" in text
    assert (
        "`lirl experiment run fig4 --scale small`, `lirl experiment run table3 --scale small "
        "--seeds 2`" in text
    )


def test_a_run_of_another_scale_is_refused_and_the_manifest_kept(tmp_path: Path) -> None:
    record_run(tmp_path, "fig4", "small", None, ["sac-warehouse-s0"])
    before = (tmp_path / FILE).read_bytes()
    with pytest.raises(ValueError, match=r"holds --scale small trials.*run --scale smoke into"):
        record_run(tmp_path, "table3", "smoke", None, ["no-maer-warehouse-s0"])
    assert (tmp_path / FILE).read_bytes() == before


def test_a_manifest_of_one_experiment_written_before_reads_as_that_experiment(
    tmp_path: Path,
) -> None:
    legacy = {"experiment": "all", "scale": "small", "seeds": None, "trials": ["a", "b"],
              "machine": "x86_64", "runs": [{"started": "2026-12-22", "load": 1.0}]}  # fmt: skip
    (tmp_path / FILE).write_text(json.dumps(legacy))
    manifest = read_manifest(tmp_path)
    assert manifest.experiments == {"all": ["a", "b"]} and len(manifest.runs) == 1
    (tmp_path / FILE).write_text('{"scale": "small"')
    with pytest.raises(ValueError, match="not an experiment manifest"):
        read_manifest(tmp_path)


def test_the_union_of_experiments_is_their_parts_in_alls_order_each_once() -> None:
    every = tuple(p.name for p in load_experiment("all").parts)
    assert tuple(p.name for p in load_experiments(["table3", "fig4"]).parts) == ("fig4", "table3")
    assert tuple(p.name for p in load_experiments(["all", "fig4"]).parts) == every
    assert load_experiments(["fig5"]).name == "fig5"


def test_status_names_each_trials_state_from_the_folder_alone(tmp_path: Path) -> None:
    from lirl.experiments.status import folder_status, status_text
    from lirl.runs.config import RunConfig
    from lirl.runs.config_file import write_run_config

    ids = ["done-s0", "halfway-s0", "fresh-s0", "spiral-stc-office", "later-s0"]
    record_run(tmp_path, "table2", "small", None, ids)
    _finished(tmp_path, "done-s0", "sac")
    for trial_id, step in (("halfway-s0", 500), ("fresh-s0", None)):
        folder = tmp_path / "trials" / trial_id
        (folder / "run" / "checkpoints").mkdir(parents=True)
        (folder / "run.toml").write_text(write_run_config(RunConfig(total_steps=1000)))
        if step is not None:
            (folder / "run" / "checkpoints" / f"step_{step:010d}").mkdir()
    (tmp_path / "trials" / "spiral-stc-office").mkdir()
    states = {t.id: t.text() for t in folder_status(tmp_path)}
    assert states == {
        "done-s0": "finished",
        "halfway-s0": "under way: 500 of 1,000 env steps",
        "fresh-s0": "under way: no checkpoint",
        "spiral-stc-office": "under way: evaluating",
        "later-s0": "not started",
    }
    assert "1 finished, 3 under way, 1 not started" in status_text(tmp_path)


def test_status_estimates_the_time_left_from_the_finished_trials_likest_each(
    tmp_path: Path,
) -> None:
    from lirl.experiments.status import status_text
    from lirl.runs.config import RunConfig
    from lirl.runs.config_file import write_run_config

    ids = ["sac-office-s0", "sac-office-s1", "sac-outdoor-s0", "ppo-office-s0", "ppo-office-s1"]
    ids += ["spiral-stc-office", "spiral-stc-warehouse"]
    ids += ["lirl-warehouse-s0", "no-maer-warehouse-s0"]
    record_run(tmp_path, "all", "small", None, ids)
    for trial_id, trained, evaluated in (
        ("sac-office-s0", 2400.0, 600.0),
        ("ppo-office-s0", 100.0, None),  # finished before evaluations were timed
        ("spiral-stc-office", 0.0, None),  # a planner, untimed: no basis
        ("lirl-warehouse-s0", 3600.0, 0.0),
    ):
        _finished(tmp_path, trial_id, trial_id.rsplit("-", 2)[0])
        path = tmp_path / "trials" / trial_id / "result.json"
        result = json.loads(path.read_text()) | {"training": {"train_seconds": trained}}
        result |= {"agent": trial_id.rsplit("-", 2)[0], "trained": trained > 0}
        if evaluated is not None:
            result["evaluation_seconds"] = evaluated
        path.write_text(json.dumps(result))
    halfway = tmp_path / "trials" / "sac-office-s1"
    (halfway / "run" / "checkpoints" / f"step_{500:010d}").mkdir(parents=True)
    (halfway / "run.toml").write_text(write_run_config(RunConfig(total_steps=1000)))
    # sac-office-s1: half its row's training and all its evaluation, 1,200 + 600 s;
    # sac-outdoor-s0: its variant's on the office, 3,000 s; ppo-office-s1: its row's training
    # only, 100 s; no-maer-warehouse-s0: its agent's (lirl) on the warehouse, 3,600 s;
    # spiral-stc-warehouse: nothing to go by. 8,500 s.
    assert status_text(tmp_path).splitlines()[-1] == (
        "left: about 2.4 core-hours for 4 of the 5 unfinished trials, by the finished trials "
        "of their rows, variants or agents (evaluation left out where none of those timed "
        "it); 1 have no finished trial like them to go by"
    )


def test_the_throughput_table_gives_each_trials_training_and_evaluation_seconds(
    tmp_path: Path,
) -> None:
    record_run(tmp_path, "table2", "small", None, ["sac-warehouse-s0", "spiral-stc-warehouse"])
    _finished(tmp_path, "sac-warehouse-s0", "sac")
    _finished(tmp_path, "spiral-stc-warehouse", "spiral-stc")
    timing = {
        "sac-warehouse-s0": {
            "training": {"env_steps": 15000, "train_seconds": 600.0, "steps_per_s": 25.0},
            "evaluation_seconds": 123.4,
        },
        "spiral-stc-warehouse": {"training": {}, "evaluation_seconds": 45.0},
    }
    for trial_id, extra in timing.items():
        path = tmp_path / "trials" / trial_id / "result.json"
        path.write_text(json.dumps(json.loads(path.read_text()) | extra))
    write_report(tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "| sac-warehouse-s0 | 15000 | 600 | 25.0 | 123 |" in text
    assert "| spiral-stc-warehouse | – | – | – | 45 |" in text
