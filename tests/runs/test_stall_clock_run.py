"""A run that observes the stall clock trains, and is scored in a world given without one:
``lirl eval`` adds the clock the policy observes (it reads the episode, changes nothing)."""

from __future__ import annotations

import json
from pathlib import Path

from lirl.cli import main
from tests.learning_fixtures import walled_room


def test_a_run_with_the_stall_clock_is_evaluated_on_maps_given_without_it(
    tmp_path: Path,
) -> None:
    world = walled_room(tmp_path)
    where = ["--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    assert world.map_path is not None
    run = tmp_path / "run"
    argv = ["train", "--agent", "sac", *where, "--steps", "12", "--set", "learning_starts=10"]
    argv += ["--set", "world.observation.stall_clock=60", "--set", "buffer_capacity=100"]
    assert main([*argv, "--out", str(run), "--no-progress"]) == 0
    saved = json.loads((run / "config.json").read_text())
    assert saved["env_kwargs"]["config"]["observation"]["stall_clock"] == 60
    corpus = tmp_path / "maps"
    corpus.mkdir()
    (corpus / "room.npy").write_bytes(Path(world.map_path).read_bytes())
    each = ["--meters-per-pixel", "0.075", "--episodes", "1", "--max-steps", "20", "--quiet"]
    for maps in (["--map", str(world.map_path)], ["--maps", str(corpus)]):
        scored = tmp_path / "eval.json"
        assert main(["eval", "--agent", str(run), *maps, *each, "--json", str(scored)]) == 0
        assert json.loads(scored.read_text())["summary"]["coverage"]["n"] == 1
    other = ["--set", "observation.stall_clock=30"]
    assert main(["eval", "--agent", str(run), "--map", str(world.map_path), *each, *other]) == 2
