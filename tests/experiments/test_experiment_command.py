"""`lirl experiment run all --scale smoke` runs through Ray, survives a kill without redoing
finished trials, and `lirl experiment report` writes every table and figure of the paper."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lirl.cli import main
from lirl.experiments.spec import load_experiment, load_scale, trials
from lirl.experiments.trial import RESULT

LIRL = [sys.executable, "-m", "lirl.cli"]


def test_every_experiment_has_a_grid_at_every_scale() -> None:
    smoke = trials(load_experiment("all"), "smoke")
    ids = [t.id for t in smoke]
    assert len(ids) == len(set(ids))  # a shared trial runs once
    assert {"lirl-warehouse-s0", "no-maer-warehouse-s0", "spiral-stc-outdoor"} <= set(ids)
    outdoor = next(t for t in smoke if t.id == "lirl-outdoor-s0")
    assert outdoor.protocol.changes  # Fig. 5's changes reach Table 2's Map3 trials
    small = trials(load_experiment("table2"), "small")
    assert {t.seed for t in small if t.trained} == {0, 1, 2}
    assert all(t.config.total_steps == load_scale("small")["env_steps"] for t in small if t.config)
    paper = trials(load_experiment("table3"), "paper", seeds=1)
    assert all(t.config.env_kwargs["config"]["map_size"] is None for t in paper if t.config)


def test_a_bad_name_or_scale_is_refused_before_ray_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["experiment", "run", "table9", "--out", str(tmp_path / "x")]) == 2
    assert "unknown experiment 'table9'" in capsys.readouterr().err
    assert main(["experiment", "run", "all", "--scale", "huge", "--out", str(tmp_path / "x")]) == 2
    assert "--scale must be one of" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _results(out: Path) -> dict[str, float]:
    return {p.parent.name: p.stat().st_mtime_ns for p in (out / "trials").glob(f"*/{RESULT}")}


@pytest.mark.slow
def test_smoke_suite_is_killed_resumed_and_reported(tmp_path: Path) -> None:
    out = tmp_path / "smoke"
    argv = [*LIRL, "experiment", "run", "all", "--scale", "smoke", "--out", str(out), "--quiet"]
    env = {**os.environ, "RAY_DEDUP_LOGS": "0"}
    first = subprocess.Popen(argv, start_new_session=True, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.monotonic() + 240
    while len(_results(out)) < 4 and time.monotonic() < deadline and first.poll() is None:
        time.sleep(0.5)
    os.killpg(first.pid, signal.SIGKILL)  # the command, its Ray and every trial worker
    first.wait()
    before = _results(out)
    expected = [t.id for t in trials(load_experiment("all"), "smoke")]
    assert 4 <= len(before) < len(expected), "the kill should land mid-experiment"
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    after = _results(out)
    assert sorted(after) == sorted(expected)
    assert all(after[k] == v for k, v in before.items())  # finished trials were not redone
    assert main(["experiment", "report", str(out), "--html"]) == 0
    text = (out / "report.md").read_text()
    headings = ("## Verdicts at a glance", "## Table 2", "## Fig. 4", "## Fig. 5", "## Table 3")
    for heading in (*headings, "## How the evaluation"):
        assert heading in text
    agents = (
        "lirl",
        "sac",
        "ddpg",
        "ppo",
        "mb-i",
        "spiral-stc",
        "ba-star",
        "no-maer",
        "lirl-kinematic",
        "lirl-kinematic-reward",
    )
    for agent in agents:
        assert f"| {agent} |" in text
    assert text.count("**Claim:") == 19  # Table 2's 3, Fig. 4's 10, Fig. 5's 1, Table 3's 5
    glance = text.split("## Verdicts at a glance")[1].split("## Table 2")[0]
    assert glance.count("\n| Table 2 |") == 3 and glance.count("\n| Fig. 4 |") == 10
    assert "data:image/png;base64," in (out / "report.html").read_text()
    manifest = json.loads((out / "experiment.json").read_text())
    assert len(manifest["runs"]) == 2
    code = manifest["runs"][-1]["code"]
    assert code.startswith("lirl ") and f"trials by code {code} ({len(expected)})" in text


@pytest.mark.slow
def test_a_run_joins_a_running_cluster_keeps_tunes_state_where_told_and_leaves_it_up(
    tmp_path: Path,
) -> None:
    import ray

    context = ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        out, shared = tmp_path / "out", tmp_path / "shared"
        argv = [*LIRL, "experiment", "run", "fig5", "--scale", "smoke", "--seeds", "1",
                "--address", context.address_info["gcs_address"], "--out", str(out),
                "--storage", str(shared), "--quiet"]  # fmt: skip
        done = subprocess.run(argv, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        expected = [t.id for t in trials(load_experiment("fig5"), "smoke", seeds=1)]
        assert sorted(_results(out)) == sorted(expected)
        assert any(shared.iterdir()) and not (out / "ray").exists()
        # The command was a driver of this cluster (Ray's own job table: no public API
        # reads it without the dashboard), and it left the cluster running.
        drivers = [job["Entrypoint"] for job in ray._private.state.jobs()]
        assert any("experiment run fig5" in entrypoint for entrypoint in drivers)
        assert all(node["Alive"] for node in ray.nodes())
    finally:
        ray.shutdown()


def test_every_trial_is_a_run_config_lirl_train_reads_back(tmp_path: Path) -> None:
    from lirl.runs.config_file import read_run_config, write_run_config

    for trial in trials(load_experiment("all"), "small", seeds=1):
        if trial.config is None:
            continue
        path = tmp_path / f"{trial.id}.toml"
        path.write_text(write_run_config(trial.config))
        assert read_run_config(path) == trial.config, trial.id


def test_small_scale_trains_on_a_short_horizon_and_evaluates_at_the_worlds_cap() -> None:
    from lirl.experiments.spec import trial_world, world_config
    from lirl.world.env import fixed_map
    from lirl.world.state import map_facts

    settings = load_scale("small")
    trial = next(t for t in trials(load_experiment("fig4"), "small") if t.trained)
    trained_on = trial.config.env_kwargs["config"]["episode"]["max_time"]
    world = world_config(trial.world, settings)
    truth_map = fixed_map(world)
    assert truth_map is not None
    ideal = world.ideal_time(map_facts(truth_map, world).largest_reachable_area)
    assert trained_on == pytest.approx(settings["train_time_cap"] * ideal)
    # enough training episodes for a learning curve, at most the budget's worth
    episodes = trial.config.total_steps * world.episode.dt / trained_on
    assert 20 <= episodes <= 40  # scales.toml: "about 24 episodes on the warehouse"
    evaluated_on = trial_world(trial, settings, changed=False).episode.max_time
    assert evaluated_on == world.episode.max_time > trained_on
    prior = next(t for t in trials(load_experiment("fig4"), "small") if "kinematic" in t.id)
    assert prior.config is not None and prior.config.lim is not None
    assert prior.config.lim.prior == "kinematic"


def test_the_ablation_claim_counts_ablations_only() -> None:
    claim = load_experiment("table3").claims[0]
    assert set(claim["ablations"]) < set(load_experiment("table3").variants)
    assert "lirl-kinematic" not in claim["ablations"]


def test_the_variants_beyond_the_papers_are_named_as_ours() -> None:
    """Fig. 4 draws the paper's agents apart from ours: every variant is one or the other."""
    papers = set(load_experiment("table2").variants)
    for name in ("fig4", "table3"):
        experiment = load_experiment(name)
        beyond = set(experiment.variants) - papers - {"no-maer", "no-lim", "no-mspl", "fixed-n5"}
        assert set(experiment.ours) == beyond, name
    assert set(load_experiment("all").ours) == set(load_experiment("fig4").ours)


@pytest.mark.slow
def test_trials_added_to_an_experiment_run_beside_tunes_restored_state(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A grid that grew since Tune saved its state (a variant added to the file) runs the
    new trials too, instead of restoring the old grid and leaving them undone."""
    from lirl.experiments import tune_runner

    grid = [t for t in trials(load_experiment("table2"), "smoke") if not t.trained]
    shown = grid[:1]
    monkeypatch.setattr(tune_runner, "trials", lambda *_args, **_kwargs: shown)
    out = tmp_path / "grown"
    tune_runner.run_experiment("table2", "smoke", out, progress=False)
    shown = grid[:2]
    results = tune_runner.run_experiment("table2", "smoke", out, progress=False)
    assert sorted(r["id"] for r in results) == sorted(t.id for t in grid[:2])


def test_a_claim_naming_no_variant_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    from lirl.experiments import spec

    data = spec._read("fig4")
    data["claims"] = [{**data["claims"][1], "against": "sca"}]
    monkeypatch.setattr(spec, "_read", lambda name: data)
    with pytest.raises(
        ValueError,
        match=r"fig4: claim 'lirl-covers-more-at-equal-steps' names no variant \['sca'\]",
    ):
        spec.load_experiment("fig4")
