"""A run is a file: `lirl config show` writes it, `lirl train --config` reads it back unchanged,
`--set` reaches every field, the shipped recipes train, and runs saved earlier still resume."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import build_parser, main
from lirl.commands.run_options import new_config
from lirl.runs.config import RunConfig, config_from_dict
from lirl.runs.config_file import read_run_config, recipe_names, write_run_config
from lirl.runs.run_dir import saved_config
from lirl.runs.training_loop import train

FIXTURES = Path(__file__).parent / "fixtures" / "v0.1"


def show(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main(["config", "show", *argv]) == 0
    return capsys.readouterr().out


def room(tmp_path: Path) -> Path:
    grid = np.zeros((40, 40), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(tmp_path / "room.npy", grid)
    return tmp_path / "room.npy"


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["--agent", "lirl", "--scenario", "warehouse", "--set", "lirl.horizon=3"],
        ["--agent", "mb-i", "--scenario", "outdoor", "--preset", "rl-cpp-large"],
        ["--agent", "ppo", "--scenario", "Pendulum-v1", "--set", "ppo.n_steps=64"],
        ["--set", "prior_data.planner=frontier", "--set", "warm_start.expert=ba-star"],
        ["--set", "curriculum=default", "--set", "max_seconds=30", "--set", "sac.hidden=64,64"],
    ],
)
def test_config_show_is_read_back_unchanged(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = show(capsys, *argv)
    (tmp_path / "run.toml").write_text(text)
    assert main(["train", "--config", str(tmp_path / "run.toml"), "--dry-run"]) == 0
    assert capsys.readouterr().out == text
    # ...and it is the config itself, not only the same text.
    expected = new_config(build_parser().parse_args(["train", *argv]))
    assert read_run_config(tmp_path / "run.toml") == expected


def test_config_show_pipes_into_train_from_stdin(tmp_path: Path) -> None:
    lirl = [sys.executable, "-m", "lirl.cli"]
    shown = subprocess.run([*lirl, "config", "show", "--agent", "lirl"], capture_output=True,
                           text=True, check=True).stdout  # fmt: skip
    read = subprocess.run([*lirl, "train", "--config", "/dev/stdin", "--dry-run"], input=shown,
                          capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert read == shown and 'agent = "lirl"' in shown
    assert not (tmp_path / "runs").exists()


def test_set_reaches_every_section_and_the_world(tmp_path: Path) -> None:
    argv = ["train", "--agent", "lirl", "--map", str(room(tmp_path)), "--meters-per-pixel", "0.1"]
    for setting in ("sac.gamma=0.98", "lirl.horizon=3", "world.robot.radius=0.15",
                    "lim.horizon=4", "encoder.grouped=false", "seed=5"):  # fmt: skip
        argv += ["--set", setting]
    config = new_config(build_parser().parse_args(argv))
    assert (config.sac.gamma, config.lirl.horizon, config.seed) == (0.98, 3, 5)
    assert config.lim is not None and config.lim.horizon == 4
    assert config.encoder.grouped is False
    assert config.env_kwargs["config"]["robot"]["radius"] == 0.15


def test_settings_that_need_each_other_apply_in_either_order(tmp_path: Path) -> None:
    base = ["train", "--agent", "lirl", "--map", str(room(tmp_path)), "--meters-per-pixel", "0.1"]
    needs = ["--set", "lim.contacts=true", "--set", "lim.reward=swept"]
    for argv in ([*base, *needs, "--set", "lim.prior=kinematic"],
                 [*base, "--set", "lim.prior=kinematic", *needs]):  # fmt: skip
        config = new_config(build_parser().parse_args(argv))
        assert config.lim is not None
        assert (config.lim.prior, config.lim.contacts, config.lim.reward) == (
            "kinematic",
            True,
            "swept",
        )
    with pytest.raises(ValueError, match="set lim.prior='kinematic'"):
        new_config(build_parser().parse_args([*base, *needs]))


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("sac.gama=0.9", "unknown setting 'sac.gama'; did you mean 'sac.gamma'"),
        ("sac.gamma=high", "sac.gamma must be a number, got 'high'"),
        ("sac.gamma=2", "sac.gamma must lie in [0, 1], got 2.0"),
        ("mirror=perhaps", "mirror must be true or false, got 'perhaps'"),
        ("world.robot.radios=0.3", "'robot.radios'; did you mean 'robot.radius'"),
        ("agent=dqn", "agent must be one of"),
        ("gamma", "--set expects PATH=VALUE"),
    ],
)
def test_a_bad_setting_is_one_line_naming_the_path(
    setting: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["train", "--set", setting, "--out", str(tmp_path / "run"), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "run").exists()


def test_a_bad_run_file_names_the_file_and_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "run.toml"
    for text, message in (
        ("[sac]\nbatch = 64\n", "unknown setting 'sac.batch'; did you mean 'sac.batch_size'"),
        ("n_env = 4\n", "unknown setting 'n_env'; did you mean 'n_envs'"),
        ("[sac\n", "not valid TOML"),
        ('[world]\nmap_path = "x.png"\n', "world.map_path needs world.meters_per_pixel"),
    ):
        bad.write_text(text)
        assert main(["train", "--config", str(bad), "--dry-run"]) == 2
        err = capsys.readouterr().err
        assert str(bad) in err and message in err and err.count("\n") == 1, err


def test_train_help_lists_at_most_twenty_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    options = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  -")]
    assert 10 < len(options) <= 20, options


TINY = [
    "--steps", "32", "--envs", "2", "--set", "learning_starts=16", "--set", "sac.batch_size=8",
    "--set", "buffer_capacity=200", "--set", "eval_every=1000000", "--set", "compile=false",
    "--set", "checkpoint_every=1000000", "--set", "critic_warmup=8", "--no-progress",
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("recipe", recipe_names())
def test_every_shipped_recipe_trains_at_tiny_scale(recipe: str, tmp_path: Path) -> None:
    stage = '[[stages]]\nname = "rooms"\nrooms = { min_side = 16.0, max_side = 20.0 }\n'
    (tmp_path / "rooms.toml").write_text(stage)
    text = (Path(__file__).parents[2] / "src" / "lirl" / "configs" / f"{recipe}.toml").read_text()
    argv = ["train", "--config", recipe, *TINY, "--out", str(tmp_path / "run")]
    if "[world]" not in text:  # the recipe leaves the world (and its maps) to the user
        argv += ["--map", str(room(tmp_path)), "--meters-per-pixel", "0.1", "--preset", "rl-cpp"]
        argv += ["--set", f"curriculum={tmp_path / 'rooms.toml'}"]
    if "prior_data" in text:
        argv += ["--set", "prior_data.episodes=1", "--set", "prior_data.capacity=400"]
    if "warehouse" in text:  # a tiny warehouse variant, or its maps take a minute to draw
        argv += ["--set", "world.map_seed=4"]
    assert main(argv) == 0
    config = saved_config(tmp_path / "run")
    shipped = read_run_config(recipe, RunConfig())
    assert config.agent == shipped.agent and config.init_from == shipped.init_from
    assert config.sac.initial_alpha == shipped.sac.initial_alpha
    assert (config.prior_data is None) == (shipped.prior_data is None)


def test_a_run_saved_before_the_layout_move_loads_and_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(FIXTURES, tmp_path / "old")
    monkeypatch.chdir(tmp_path / "old")  # its map path is relative, as it was written
    run = tmp_path / "old" / "run-sac"
    saved = saved_config(run)
    assert saved.total_steps == 120 and saved.agent == "sac"
    resumed = train(replace(saved, total_steps=160), run, resume=True)
    assert resumed.state.step == 160
    assert main(["train", "--resume", str(run), "--steps", "200", "--no-progress"]) == 0
    for name in ("sac", "lirl"):
        data = json.loads((FIXTURES / f"config_{name}_golden.json").read_text())
        assert config_from_dict(data).agent == name


def test_write_and_read_are_inverse_for_a_curriculum_with_maps(tmp_path: Path) -> None:
    maps = tmp_path / "maps"
    maps.mkdir()
    room(maps)
    curriculum = tmp_path / "c.toml"
    curriculum.write_text(
        '[[stages]]\nname = "m"\nmaps = ["maps/room.npy"]\nmeters_per_pixel = 0.1\n'
    )
    argv = ["train", "--map", str(maps / "room.npy"), "--meters-per-pixel", "0.1"]
    config = new_config(build_parser().parse_args([*argv, "--set", f"curriculum={curriculum}"]))
    assert config.curriculum is not None
    assert config.curriculum.stages[0].maps == (str(maps / "room.npy"),)
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "run.toml").write_text(write_run_config(config))
    assert read_run_config(tmp_path / "elsewhere" / "run.toml") == config
    assert replace(config, seed=1) != config  # the comparison can fail


def test_validation_maps_are_found_from_the_run_file_or_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lirl.runs.config_file import apply_settings

    (tmp_path / "recipes").mkdir()
    run_file = tmp_path / "recipes" / "run.toml"
    run_file.write_text('eval_maps = "../maps/validation"\n')
    assert read_run_config(run_file).eval_maps == str(tmp_path / "maps" / "validation")
    monkeypatch.chdir(tmp_path)
    config = apply_settings(RunConfig(), ["eval_maps=split/*.png"])
    assert config.eval_maps == str(tmp_path / "split" / "*.png")
    assert apply_settings(config, ["eval_maps=none"]).eval_maps is None


def test_a_start_pose_in_a_wall_is_refused_before_the_run_writes_anything(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pose = ["--set", "world.start_pose=[0.0, 0.0, 0.0]", "--set", "learning_starts=10"]
    for extra in (["--dry-run"], ["--steps", "20"]):
        out = tmp_path / "run"
        assert main(["train", "--scenario", "office", *pose, "--out", str(out), *extra]) == 2
        assert "start pose (0.00, 0.00) lies inside an obstacle" in capsys.readouterr().err
        assert not out.exists()


def test_a_dry_run_refuses_what_a_fresh_run_refuses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    room = tmp_path / "room.npy"
    np.save(room, np.pad(np.zeros((40, 40), np.uint8), 1, constant_values=1))
    world = ["--map", str(room), "--meters-per-pixel", "0.1"]
    never_learns = ["--set", "learning_starts=50", "--steps", "20"]
    no_maps = ["--set", f"eval_maps={tmp_path / 'none' / '*.png'}"]
    for bad, said in ((never_learns, "learning_starts (50) is larger than total_steps (20)"),
                      (no_maps, "no map files")):  # fmt: skip
        assert main(["train", *world, *bad, "--dry-run"]) == 2
        assert said in capsys.readouterr().err
    assert main(["train", *world, "--dry-run"]) == 0
