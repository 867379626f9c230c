"""`lirl demo` runs the learned agent beside the planner and says which reached 95 % first."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from lirl.cli import main
from lirl.runs import pretrained
from lirl.runs.training_loop import train
from lirl.world.grid import read_map_file
from tests.learning_fixtures import tiny_map_run, walled_room


def test_demo_puts_a_learned_agent_beside_the_planner(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = walled_room(tmp_path)
    train(tiny_map_run(world, total_steps=10), tmp_path / "run")
    out = tmp_path / "demo"
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    assert main([*args, "--agent", str(tmp_path / "run"), "--out", str(out)]) == 0
    for name in ("planner_path.png", "learned_path.png", "coverage.png", "metrics.json"):
        assert (out / name).is_file()
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["episodes"]) == {"spiral-stc", str(tmp_path / "run")}
    printed = capsys.readouterr().out
    assert "collisions/min" in printed
    planner_row = next(line for line in printed.splitlines() if line.startswith("spiral-stc"))
    coverage = float(planner_row.split()[1])
    assert coverage == pytest.approx(metrics["episodes"]["spiral-stc"]["coverage"], abs=0.01)
    assert 0.0 < coverage <= 100.0  # per cent, printed as the harness reports it
    assert "faster to 95 %: spiral-stc" in printed or "neither reached 95 %" in printed


def test_demo_without_a_shipped_agent_runs_the_planner_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(pretrained, "available_models", lambda models_dir=None: {})
    world = walled_room(tmp_path)
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    assert main([*args, "--out", str(tmp_path / "demo")]) == 0
    assert "no learned agent ships for mapfile yet" in capsys.readouterr().out
    assert main(["demo", "--map", str(world.map_path)]) == 2
    assert "--map needs --meters-per-pixel" in capsys.readouterr().err


def test_the_room_demo_draws_a_room_for_the_learned_agent_s_own_robot(tmp_path: Path) -> None:
    world = walled_room(tmp_path)
    world = replace(world, robot=replace(world.robot, radius=0.2, tool_radius=0.2))
    run = tmp_path / "run"
    config = tiny_map_run(world, total_steps=10)
    train(replace(config, env_id="lirl/Coverage-v0", env_kwargs={"config": world.to_dict()}), run)
    out = tmp_path / "demo"
    assert main(["demo", "--scenario", "room", "--agent", str(run), "--out", str(out)]) == 0
    first = json.loads((out / "metrics.json").read_text())
    shown = first["world"]
    assert shown["robot"] == world.to_dict()["robot"]  # not the default map-file robot's 0.15 m
    assert shown["map_path"] == str(out / "room.png")
    room = read_map_file(out / "room.png")
    assert room.any() and not room.all()
    argv = ["demo", "--scenario", "room", "--agent", str(run), "--out", str(out), "--stochastic"]
    assert main(argv) == 0
    assert read_map_file(out / "room.png").tolist() == room.tolist()  # --seed draws the room
    sampled = json.loads((out / "metrics.json").read_text())["episodes"]
    length = {agent: e["path_length_m"] for agent, e in first["episodes"].items()}
    assert sampled["spiral-stc"]["path_length_m"] == length["spiral-stc"]
    assert sampled[str(run)]["path_length_m"] != length[str(run)]  # only the learned one samples


def test_the_office_demo_drives_the_rooms_agent_with_the_large_sensor(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from lirl.commands import demo

    shipped = pretrained.available_models()  # the preset comes from the card, its one source
    assert shipped["sac-rooms-2272k"]["presets"]["office"] == "rl-cpp-large"
    assert demo.shipped_agent("office") == ("pretrained:sac-rooms-2272k", "rl-cpp-large")
    assert demo.shipped_agent("warehouse") == ("pretrained:sac-warehouse", "rl-cpp-large")
    rooms = {
        "presets": {"office": "rl-cpp-large", "warehouse": "rl-cpp-large", "mapfile": "rl-cpp"}
    }
    monkeypatch.setattr(
        pretrained, "available_models", lambda models_dir=None: {"sac-rooms": rooms}
    )
    assert demo.shipped_agent("office") == ("pretrained:sac-rooms", "rl-cpp-large")
    assert demo.shipped_agent("outdoor") == (None, None)
    both = {"sac-rooms": rooms, "sac-rooms-2272k": rooms}
    monkeypatch.setattr(pretrained, "available_models", lambda models_dir=None: both)
    # the rooms agent that drives the office robot best, not the one best in rooms
    assert demo.shipped_agent("office") == ("pretrained:sac-rooms-2272k", "rl-cpp-large")
    assert demo.shipped_agent("room") == ("pretrained:sac-rooms", None)
    assert demo.shipped_agent("mapfile") == ("pretrained:sac-rooms", None)  # its own sensor
    monkeypatch.setattr(
        pretrained,
        "available_models",
        lambda models_dir=None: {"sac-rooms": rooms, "sac-warehouse": {"presets": {}}},
    )
    assert demo.shipped_agent("warehouse") == ("pretrained:sac-warehouse", None)  # card says none
    world = walled_room(tmp_path)
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    assert main([*args, "--preset", "rl-cpp-large", "--out", str(tmp_path / "demo")]) == 2
    assert "--preset sets the sensor of a --scenario world" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--seed", "-1"], "--seed must be a non-negative integer, got -1"),
        (["--planner", "nope"], "--planner 'nope' is not a classical planner"),
        (["--agent", "pretrained:nope"], "--agent pretrained:nope: unknown pretrained model"),
        (["--agent", "spiral-stc"], "--agent 'spiral-stc' is a planner"),
    ],
    ids=["negative seed", "unknown planner", "unknown shipped model", "a planner as --agent"],
)
def test_a_bad_demo_flag_is_named_and_refused_before_any_work(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    flags: list[str],
    named: str,
) -> None:
    from lirl.evaluation import harness

    ran: list[object] = []
    monkeypatch.setattr(harness, "run_episode", lambda *a, **k: ran.append(a))
    world = walled_room(tmp_path)
    out = tmp_path / "demo"
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075", "--out", str(out)]
    assert main([*args, *flags]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err, err
    assert "unknown agent" not in err
    assert not ran and not out.exists()  # no episode run, no file written


def test_the_demo_table_says_not_reached_for_a_time_never_reached() -> None:
    from lirl.commands import demo

    episodes = {
        "spiral-stc": {"coverage": 99.1, "t95_min": 4.25, "path_efficiency": 0.8},
        "pretrained:sac-rooms": {"coverage": 61.0, "t95_min": float("nan")},
    }
    for e in episodes.values():
        e["collisions_per_min"] = 0.0
        e.setdefault("path_efficiency", 0.5)
    table = demo._table(episodes)
    learned = next(line for line in table.splitlines() if line.startswith("pretrained"))
    assert "not reached" in learned and "nan" not in table
    assert learned.split()[1:3] == ["61.00", "not"]
    assert "4.25" in table


def test_the_demo_shows_progress_while_it_runs_and_writes_the_gif(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(pretrained, "available_models", lambda models_dir=None: {})
    world = walled_room(tmp_path)
    out = tmp_path / "demo"
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075", "--gif"]
    assert main([*args, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    # Not a terminal (captured): plain progress lines, from the start to the written GIF.
    lines = err.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("spiral-stc episode"))
    assert lines[first].startswith("spiral-stc episode (simulated min) 0.0/")
    last = max(i for i, line in enumerate(lines) if line.startswith("spiral-stc episode"))
    assert last > first and "coverage 9" in lines[last]  # the end of the episode, ≥ 90 %
    assert f"spiral-stc: writing {out / 'planner_episode.gif'}" in err
    assert (out / "planner_episode.gif").is_file()
