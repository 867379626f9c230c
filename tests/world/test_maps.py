"""Map files load as obstacle grids; broken ones give a clear error naming the file."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lirl.world.config import EnvConfig, ObstacleChange
from lirl.world.env import CoverageEnv
from lirl.world.grid import load_map, read_map_file, resample_obstacles
from lirl.world.scenarios import scenario_config

from .conftest import small_config, walled_room

SHARED_MAPS = Path(__file__).resolve().parents[3] / "shared" / "maps" / "rl-cpp"


def test_png_white_is_free_black_and_grey_are_obstacles(tmp_path: Path) -> None:
    pixels = np.full((20, 30), 255, dtype=np.uint8)
    pixels[5, 7] = 0
    pixels[6, 8] = 128  # rl-cpp's obstacle that starts unknown: every obstacle does here
    Image.fromarray(pixels).save(tmp_path / "map.png")
    grid = read_map_file(tmp_path / "map.png")
    assert grid.shape == (20, 30)
    assert grid[5, 7] and grid[6, 8] and grid.sum() == 2


def test_rgb_png_loads_like_grey(tmp_path: Path) -> None:
    pixels = np.full((10, 10, 3), 255, dtype=np.uint8)
    pixels[2, 3] = 0
    Image.fromarray(pixels).save(tmp_path / "rgb.png")
    assert read_map_file(tmp_path / "rgb.png").sum() == 1


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nowhere.png"):
        read_map_file(tmp_path / "nowhere.png")


def test_truncated_png_is_refused(tmp_path: Path) -> None:
    Image.fromarray(np.full((64, 64), 255, dtype=np.uint8)).save(tmp_path / "good.png")
    data = (tmp_path / "good.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="cut.png"):
        read_map_file(tmp_path / "cut.png")


def test_text_file_is_not_an_image(tmp_path: Path) -> None:
    (tmp_path / "notes.png").write_text("not a picture")
    with pytest.raises(ValueError, match="not a readable image"):
        read_map_file(tmp_path / "notes.png")


def test_truncated_npy_is_refused(tmp_path: Path) -> None:
    np.save(tmp_path / "map.npy", np.zeros((50, 50), dtype=np.uint8))
    data = (tmp_path / "map.npy").read_bytes()
    (tmp_path / "cut.npy").write_bytes(data[:100])
    with pytest.raises(ValueError, match="cut.npy"):
        read_map_file(tmp_path / "cut.npy")


def test_npy_with_nan_is_refused_by_name(tmp_path: Path) -> None:
    grid = np.zeros((20, 20))
    grid[3, 4] = np.nan
    np.save(tmp_path / "broken.npy", grid)
    with pytest.raises(ValueError, match="broken.npy.*NaN"):
        read_map_file(tmp_path / "broken.npy")


def test_map_without_free_space_is_refused(tmp_path: Path) -> None:
    np.save(tmp_path / "solid.npy", np.ones((20, 20), dtype=np.uint8))
    with pytest.raises(ValueError, match="no free space"):
        load_map(tmp_path / "solid.npy", 0.1, 0.1)


def test_map_too_tight_for_the_robot_is_refused(tmp_path: Path) -> None:
    grid = np.ones((20, 20), dtype=np.uint8)
    grid[5:8, 5:8] = 0
    np.save(tmp_path / "tight.npy", grid)
    with pytest.raises(ValueError, match="robot fits"):
        CoverageEnv(EnvConfig.from_map_file(tmp_path / "tight.npy", 0.1)).reset(seed=0)


def test_a_cell_too_coarse_for_the_tool_names_a_scale_that_works(tmp_path: Path) -> None:
    """A free 400 px map at 0.5 m/px: every cell is wider than the 0.15 m tool's reach of
    r − cell/2, so nothing counts as reachable; the error says so and names 0.3 m."""
    Image.fromarray(np.full((400, 400), 255, dtype=np.uint8)).save(tmp_path / "white.png")
    with pytest.raises(ValueError) as refused:
        CoverageEnv(EnvConfig.from_map_file(tmp_path / "white.png", 0.5)).reset(seed=0)
    message = str(refused.value)
    assert "no free area is reachable" not in message
    assert "cells of 0.5 m are too coarse" in message and "tool radius (0.15 m)" in message
    assert "--meters-per-pixel 0.3" in message and "--set cell_size=0.3" in message
    for world in (
        EnvConfig.from_map_file(tmp_path / "white.png", 0.3),
        EnvConfig.from_map_file(tmp_path / "white.png", 0.5, cell_size=0.3),
    ):
        _, info = CoverageEnv(world).reset(seed=0)  # the scale it names works
        assert info["coverage"] > 0.0
    exploring = EnvConfig.from_map_file(tmp_path / "white.png", 0.5)
    exploring = replace(exploring, coverage=replace(exploring.coverage, mode="exploration"))
    CoverageEnv(exploring).reset(seed=0)  # a sensing range of metres reaches past 0.5 m cells


def test_the_readme_counts_the_shared_maps() -> None:
    """README's "holds N real maps" is the number of PNGs in ../shared/maps/rl-cpp/."""
    if not SHARED_MAPS.is_dir():
        pytest.skip("shared rl-cpp maps not present")
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    claimed = re.search(r"holds (\d+) real maps", readme)
    assert claimed is not None, "README no longer says how many maps the corpus holds"
    assert int(claimed.group(1)) == len(list(SHARED_MAPS.glob("*.png")))


def test_coarsening_keeps_thin_walls_closed() -> None:
    grid = np.zeros((40, 40), dtype=bool)
    grid[:, 17] = True  # a one-pixel wall
    coarse = resample_obstacles(grid, 0.05, 0.2)
    assert coarse.shape == (10, 10)
    assert coarse[:, 4].all()


def test_refining_keeps_the_layout() -> None:
    grid = np.zeros((10, 10), dtype=bool)
    grid[3, 4] = True
    fine = resample_obstacles(grid, 0.2, 0.1)
    assert fine.shape == (20, 20)
    assert fine[6:8, 8:10].all() and fine.sum() == 4


@pytest.mark.skipif(not SHARED_MAPS.is_dir(), reason="shared rl-cpp maps not present")
def test_every_shared_map_loads_and_resets() -> None:
    for path in sorted(SHARED_MAPS.glob("*.png"))[::8]:
        env = CoverageEnv(EnvConfig.from_map_file(path, 0.0375))
        obs, info = env.reset(seed=0)
        assert 0.0 < info["coverage"] <= 1.0, path.name
        assert env.world.reachable_area > 1.0, path.name


def test_sixteen_bit_png_is_thresholded_in_its_own_range(tmp_path: Path) -> None:
    """``convert("L")`` clipped I;16 at 255, so grey 10000 of 65535 read as free (issue 9 §5)."""
    pixels = np.full((12, 16), 65535, dtype=np.uint16)
    pixels[3, 4] = 10000
    pixels[5, 6] = 192 * 257 - 1  # just darker than the free level
    pixels[7, 8] = 192 * 257  # the free level itself
    Image.fromarray(pixels).save(tmp_path / "deep.png")
    with Image.open(tmp_path / "deep.png") as image:
        assert image.mode == "I;16"
    grid = read_map_file(tmp_path / "deep.png")
    assert grid[3, 4] and grid[5, 6] and not grid[7, 8] and grid.sum() == 2


def test_an_unsupported_pixel_mode_is_refused_by_name(tmp_path: Path) -> None:
    Image.fromarray(np.ones((8, 8), dtype=np.float32)).save(tmp_path / "float.tif")
    with pytest.raises(ValueError, match="pixel mode 'F'"):
        read_map_file(tmp_path / "float.tif")


@pytest.mark.parametrize("suffix", [".npy", ".png"])
def test_a_map_above_the_cell_limit_is_refused_with_how_to_raise_it(
    tmp_path: Path, suffix: str
) -> None:
    path = tmp_path / f"big{suffix}"
    pixels = np.full((60, 50), 255, dtype=np.uint8)
    np.save(path, pixels) if suffix == ".npy" else Image.fromarray(pixels).save(path)
    with pytest.raises(ValueError, match=r"3,000 cells.*--set max_map_cells=3000") as refused:
        read_map_file(path, max_cells=2999)
    assert "fewer pixels" in str(refused.value)  # a coarser cell_size would not help here
    assert read_map_file(path, max_cells=3000).shape == (60, 50)


def test_the_cell_limit_counts_the_resampled_world(tmp_path: Path) -> None:
    np.save(tmp_path / "m.npy", np.zeros((20, 20), dtype=np.uint8))
    with pytest.raises(
        ValueError, match="cell_size 0.01 m.*200×200 = 40,000 cells.*coarser cell_size$"
    ):
        load_map(tmp_path / "m.npy", 0.1, 0.01, max_cells=10_000)


def test_the_cell_limit_reaches_the_environment(room_file: Path) -> None:
    with pytest.raises(ValueError, match="max_map_cells"):
        CoverageEnv(EnvConfig.from_map_file(room_file, 0.1, max_map_cells=100))
    with pytest.raises(ValueError, match="office map .* max_map_cells"):
        CoverageEnv(scenario_config("office", max_map_cells=1000))


def test_a_decompression_bomb_is_a_clear_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    Image.fromarray(np.full((30, 30), 255, dtype=np.uint8)).save(tmp_path / "bomb.png")
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # 900 px > 2 × 100: Pillow refuses
    with pytest.raises(ValueError, match="bomb.png.*too large for Pillow"):
        read_map_file(tmp_path / "bomb.png")


def test_a_fixed_map_is_analysed_once_for_all_resets_and_envs(
    room_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Distance transform and labelling run once per map, not at every reset (issue 9 §5)."""
    from lirl.world import state

    calls = []
    original = state.feasible_centres

    def counting(*args: object) -> object:
        calls.append(1)
        return original(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(state, "feasible_centres", counting)
    config = small_config(room_file)  # a new file of this test: nothing cached yet
    first, second = CoverageEnv(config), CoverageEnv(config)
    for seed in range(3):
        first.reset(seed=seed)
        second.reset(seed=seed)
    assert len(calls) == 1
    assert first.world.feasible is second.world.feasible
    assert first.world.pose.tolist() == second.world.pose.tolist()


def test_a_rewritten_map_file_is_read_again(tmp_path: Path) -> None:
    path = tmp_path / "m.npy"
    np.save(path, walled_room())
    env = CoverageEnv(small_config(path))
    env.reset(seed=0)
    grid = walled_room()
    grid[10:20, 10:20] = 1
    np.save(path, grid)
    changed = CoverageEnv(small_config(path))
    changed.reset(seed=0)
    assert changed.world.truth[15, 15] == 1 and env.world.truth[15, 15] == 0


def test_a_change_during_an_episode_leaves_the_shared_map_alone(room_file: Path) -> None:
    block = ObstacleChange(time=0.0, kind="add", shape="rectangle", geometry=(5.0, 1.0, 2.0, 3.0))
    changing = CoverageEnv(small_config(room_file, changes=(block,)))
    changing.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    changing.step(np.zeros(2, dtype=np.float32))
    assert changing.world.truth[20, 60] == 1
    plain = CoverageEnv(small_config(room_file))
    plain.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    assert plain.world.truth[20, 60] == 0
    assert plain.world.feasible[20, 60] == 1
