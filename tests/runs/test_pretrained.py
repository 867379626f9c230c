"""Shipped models: exported weights load with weights_only, act like the run, and names resolve."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import main
from lirl.runs.agent_lookup import make_controller
from lirl.runs.config import RunConfig
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.pretrained import available_models, export_policy, load_pretrained
from lirl.runs.training_loop import train
from lirl.world.config import EnvConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config
from tests.learning_fixtures import tiny_map_run, walled_room


@pytest.fixture
def exported(tmp_path: Path) -> tuple[Path, Path, EnvConfig]:
    world = walled_room(tmp_path)
    train(tiny_map_run(world, total_steps=10), tmp_path / "run")
    models = tmp_path / "models"
    export_policy(tmp_path / "run", "sac-room", {"description": "a test"}, models)
    return tmp_path / "run", models, world


def test_an_exported_policy_acts_as_its_run_does(exported: tuple[Path, Path, EnvConfig]) -> None:
    run, models, world = exported
    assert set(available_models(models)) == {"sac-room"}
    assert (models / "sac-room.pt").stat().st_size < 10e6
    shipped, original = load_pretrained("sac-room", models), load_policy_controller(run)
    env = CoverageEnv(world)
    obs, info = env.reset(seed=4)
    shipped.reset(env)
    for _ in range(5):
        action = shipped.act(obs, info)
        np.testing.assert_array_equal(action, original.act(obs, info))
        obs, _, _, _, info = env.step(action)


def test_names_and_tampering_give_clear_errors(exported: tuple[Path, Path, EnvConfig]) -> None:
    _, models, _ = exported
    with pytest.raises(ValueError, match="unknown pretrained model 'nope'; available: sac-room"):
        load_pretrained("nope", models)
    with (models / "sac-room.pt").open("ab") as f:
        f.write(b"x")
    with pytest.raises(ValueError, match="does not match the SHA-256"):
        load_pretrained("sac-room", models)


def test_a_policy_refuses_an_env_with_other_observations(
    exported: tuple[Path, Path, EnvConfig],
) -> None:
    _, models, _ = exported
    office = CoverageEnv(scenario_config("office"))
    office.reset(seed=0)
    controller = load_pretrained("sac-room", models)
    controller.observation_space = office.observation_space  # same: accepted
    controller.reset(office)
    other = scenario_config("office")
    other = EnvConfig.from_dict(
        {**other.to_dict(), "lidar": {**other.to_dict()["lidar"], "observed_beams": 16}}
    )
    with pytest.raises(ValueError, match="does not match this env"):
        controller.reset(CoverageEnv(other))


def test_a_refused_env_names_the_preset_the_policy_was_trained_with(tmp_path: Path) -> None:
    from lirl.runs.policy_controller import training_world
    from lirl.world.overrides import build_env_config

    room_file = walled_room(tmp_path).map_path

    large = build_env_config(scenario="warehouse", preset="rl-cpp-large")
    config = RunConfig(agent="sac", env_id="lirl/Coverage-v0")
    config = replace(config, env_kwargs={"config": large.to_dict()})
    assert training_world(config) == (
        "lirl/Coverage-v0 with cells of 0.125 m and a 24-ray lidar to 11.67 m; "
        "run it with --preset rl-cpp-large"
    )
    rooms = build_env_config(map_path=room_file, meters_per_pixel=0.0375, preset="rl-cpp")
    rooms_run = replace(config, env_kwargs={"config": rooms.to_dict()})
    assert training_world(rooms_run).endswith("--preset rl-cpp")
    plain = replace(config, env_kwargs={"config": scenario_config("office").to_dict()})
    assert "--preset" not in training_world(plain)


def test_a_shipped_model_refused_on_a_scenario_names_the_preset_of_its_card(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """sac-rooms trained with rl-cpp, but its card (like the docs) drives the office with
    rl-cpp-large: a refused eval there suggests the card's preset, not the trained one."""
    argv = ["eval", "--agent", "pretrained:sac-rooms", "--scenario", "office"]
    assert main([*argv, "--episodes", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "run it with --preset rl-cpp-large (its model card's preset for the office)" in err
    assert "--preset rl-cpp;" not in err and not err.rstrip().endswith("--preset rl-cpp")
    controller = load_pretrained("sac-warehouse")  # its card names the warehouse alone
    office = CoverageEnv(scenario_config("office"))
    assert controller.preset_advice(office) == (
        "; its model card names no preset for office (--preset rl-cpp-large for warehouse)"
    )


def test_cli_lists_models_and_unknown_names_list_the_choices(
    exported: tuple[Path, Path, EnvConfig], capsys: pytest.CaptureFixture[str]
) -> None:
    _, models, _ = exported
    assert main(["models", "--dir", str(models)]) == 0
    assert "pretrained:sac-room: a test" in capsys.readouterr().out
    with pytest.raises(ValueError, match="available:"):
        make_controller("pretrained:definitely-not-shipped")
    card = json.loads((models / "sac-room.json").read_text())
    assert card["agent"] == "sac" and len(card["sha256"]) == 64


def test_a_card_line_names_a_corpus_and_whether_actions_were_sampled() -> None:
    from lirl.commands.models import _summary

    corpus = {
        "config": {
            "env": {"map_path": "/maps/a.png"},
            "maps": ["/maps/a.png", "/maps/b.png"],
            "seed": 0,
            "episodes": 1,
            "stochastic": True,
        },
        "summary": {"coverage": {"mean": 54.8}, "t95_min": {"mean": None}},
    }
    line = _summary(corpus)
    assert line.startswith("2 maps (a, b), 1 episode per map from seed 0, sampled actions")
    assert "coverage 54.8" in line
    assert "t95_min not reached" in line  # a JSON null where no episode reached 95 %
    assert "mean action" in _summary({"config": {"env": {"map_path": "/maps/a.png"}}})
    office = {"env": {"scenario": "office", "map_seed": 0, "cell_size": 0.125}}
    office["env"]["lidar"] = {"observed_beams": 24, "max_range": 11.67}
    assert _summary({"config": office}).startswith(
        "office map_seed=0 (cells of 0.125 m, 24-ray lidar to 11.67 m), "
    )
    partly = {"summary": {"t95_min": {"mean": 243.0, "n": 2, "not_reached": 10}}}
    assert "t95_min 243 (2 reached, 10 did not)" in _summary(partly)
