"""Every documented bad input (docs/runs.md, "What each error means") through ``lirl``'s main():
exit code 2 and one line on stderr naming the problem, never a traceback."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from lirl.cli import main

CASES = {
    "unknown scenario": (["train", "--scenario", "nonsense", "--out", "{tmp}/x"], "'nonsense'"),
    "negative train seed": (
        ["train", "--scenario", "Pendulum-v1", "--seed", "-1", "--out", "{tmp}/x"],
        "seed must be a non-negative integer",
    ),
    "negative eval seed": (
        ["eval", "--agent", "random", "--scenario", "office", "--seed", "-1", "--quiet"],
        "seed must be a non-negative integer",
    ),
    "negative render seed": (["render", "--agent", "{run}", "--seed", "-1"], "--seed"),
    "bad numeric flag": (
        ["train", "--scenario", "Pendulum-v1", "--envs", "0", "--out", "{tmp}/x"],
        "n_envs must be a positive integer",
    ),
    "flag that is not a number": (["train", "--steps", "many"], "argument --steps"),
    "eval on another observation space": (
        ["eval", "--agent", "{run}", "--scenario", "office", "--episodes", "1", "--quiet"],
        "observation space",
    ),
    "render of a non-coverage run": (["render", "--agent", "{run}"], "coverage worlds"),
    "--out at an existing run": (
        [
            "train",
            "--agent",
            "ddpg",
            "--scenario",
            "Pendulum-v1",
            "--steps",
            "200",
            "--out",
            "{run}",
        ],
        "already holds a run",
    ),
    "resume changing what the run learns": (
        ["train", "--resume", "{run}", "--steps", "200", "--agent", "ddpg", "--envs", "3"],
        "cannot change --agent (saved 'sac', given 'ddpg'), --envs",
    ),
    "resume of no run": (["train", "--resume", "{tmp}/nothing"], "no run to resume"),
    "resume of a run with no checkpoint": (
        ["train", "--resume", "{tmp}/no-checkpoint"],
        "no checkpoints to resume from",
    ),
    "resume and overwrite": (["train", "--resume", "{run}", "--overwrite"], "pick one"),
    "resume into another --out": (
        ["train", "--resume", "{run}", "--steps", "200", "--out", "{tmp}/other"],
        "name different runs",
    ),
    "start from weights that are not there": (
        [
            "train",
            "--scenario",
            "Pendulum-v1",
            "--set",
            "init_from={tmp}/nothing",
            "--out",
            "{tmp}/x",
        ],
        "no such checkpoint or run directory",
    ),
    "start from another agent's weights": (
        ["train", "--agent", "ddpg", "--scenario", "Pendulum-v1", "--set", "init_from={run}"]
        + ["--out", "{tmp}/x"],
        "holds a sac agent; a ddpg run cannot start from it",
    ),
    "unknown eval agent": (
        ["eval", "--agent", "no-such-planner", "--scenario", "office", "--quiet"],
        "unknown agent",
    ),
    "map without a scale": (
        ["eval", "--agent", "random", "--map", "{tmp}/map.png", "--quiet"],
        "--meters-per-pixel",
    ),
    "missing map file": (
        ["eval", "--agent", "random", "--map", "{tmp}/map.png", "--meters-per-pixel", "0.05"],
        "map.png",
    ),
    "truncated checkpoint": (
        ["eval", "--agent", "{tmp}/truncated", "--scenario", "office", "--quiet"],
        "truncated",
    ),
    "render frame step": (["render", "--agent", "{run}", "--every", "0"], "--every"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_input_is_exit_code_2_and_one_line(
    case: str, pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv, expected = CASES[case]
    (tmp_path / "no-checkpoint").mkdir()
    shutil.copy(pendulum_run / "config.json", tmp_path / "no-checkpoint")
    newest = sorted((pendulum_run / "checkpoints").iterdir())[-1]
    shutil.copytree(newest, tmp_path / "truncated")
    with (tmp_path / "truncated" / "state.pt").open("r+b") as f:
        f.truncate(100)
    before = sorted(p.name for p in (pendulum_run / "checkpoints").iterdir())
    capsys.readouterr()

    code = _exit_code([a.format(run=pendulum_run, tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("lirl ") and "Traceback" not in err
    assert expected in err
    # A refused command changes nothing in the run it names.
    assert sorted(p.name for p in (pendulum_run / "checkpoints").iterdir()) == before
    assert not (tmp_path / "x").exists()


def test_a_best_checkpoint_not_written_yet_says_when_it_will_be(
    pendulum_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    every = json.loads((pendulum_run / "config.json").read_text())["eval_every"]
    best = pendulum_run / "checkpoints" / "best"
    assert not best.exists()  # 200 steps: no periodic evaluation yet
    for argv in (
        ["eval", "--agent", str(best), "--scenario", "office", "--quiet"],
        ["render", "--agent", str(best)],
    ):
        assert _exit_code(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "unknown agent" not in err, err
        assert f"{pendulum_run} has no best checkpoint yet" in err
        assert f"first periodic evaluation, at step {every}" in err
        assert f"every {every} steps" in err and "newest checkpoint is step 200" in err


def test_eval_help_names_every_kind_of_agent(capsys: pytest.CaptureFixture[str]) -> None:
    assert _exit_code(["eval", "--help"]) == 0
    shown = " ".join(capsys.readouterr().out.split())
    assert "pretrained:NAME" in shown and "run directory" in shown and "checkpoints/best" in shown


def _exit_code(argv: list[str]) -> int | str | None:
    """main()'s exit code, whether returned or (argparse) raised as SystemExit."""
    try:
        return main(argv)
    except SystemExit as exit_:
        return exit_.code


def test_a_pipe_closed_by_its_reader_ends_the_command_quietly(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """`lirl config show | head -1`: the reader has gone, so the rest is dropped, no trace."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    with capsys.disabled(), os.fdopen(write_end, "w") as closed:
        monkeypatch.setattr("sys.stdout", closed)
        assert main(["config", "show", "--agent", "sac"]) == 141
