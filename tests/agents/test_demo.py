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

from .conftest import tiny_map_run, walled_room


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

    monkeypatch.setattr(pretrained, "available_models", lambda models_dir=None: {"sac-rooms": {}})
    assert demo.shipped_agent("office") == ("pretrained:sac-rooms", "rl-cpp-large")
    assert demo.shipped_agent("outdoor") == (None, None)
    both = {"sac-rooms": {}, "sac-rooms-2272k": {}}
    monkeypatch.setattr(pretrained, "available_models", lambda models_dir=None: both)
    # the rooms agent that drives the office robot best, not the one best in rooms
    assert demo.shipped_agent("office") == ("pretrained:sac-rooms-2272k", "rl-cpp-large")
    assert demo.shipped_agent("room") == ("pretrained:sac-rooms", None)
    monkeypatch.setattr(
        pretrained,
        "available_models",
        lambda models_dir=None: {"sac-rooms": {}, "sac-warehouse": {}},
    )
    assert demo.shipped_agent("warehouse") == ("pretrained:sac-warehouse", "rl-cpp-large")
    world = walled_room(tmp_path)
    args = ["demo", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    assert main([*args, "--preset", "rl-cpp-large", "--out", str(tmp_path / "demo")]) == 2
    assert "--preset sets the sensor of a --scenario world" in capsys.readouterr().err
