"""Checkpoints are atomic, refuse truncation and tampering, and never run code on load."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.runs.checkpoint import (
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    refused_unless_it_fits,
    remove_stale_partials,
    restore_newest,
    save_checkpoint,
)
from lirl.runs.errors import CheckpointError


def write(run: Path, step: int) -> Path:
    state = {"step": step, "w": torch.full((3,), float(step))}
    return save_checkpoint(run, step, state, {"x": np.arange(5) * step}, keep=3)


def test_round_trip(tmp_path: Path) -> None:
    path = write(tmp_path, 7)
    state, arrays = load_checkpoint(path)
    assert state["step"] == 7 and torch.equal(state["w"], torch.full((3,), 7.0))
    assert arrays is not None and np.array_equal(arrays["x"], np.arange(5) * 7)


def test_truncated_checkpoint_is_refused_and_the_previous_one_is_used(tmp_path: Path) -> None:
    write(tmp_path, 1)
    newest = write(tmp_path, 2)
    with (newest / "state.pt").open("r+b") as f:
        f.truncate(10)
    with pytest.raises(CheckpointError, match="truncated"):
        load_checkpoint(newest)
    with pytest.warns(UserWarning, match="skipping refused checkpoint"):
        fallback = latest_checkpoint(tmp_path)
    assert load_checkpoint(fallback)[0]["step"] == 1


def test_tampered_checkpoint_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, 3)
    data = bytearray((path / "buffer.npz").read_bytes())
    data[-20] ^= 0xFF
    (path / "buffer.npz").write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="tampered"):
        load_checkpoint(path)


def test_a_checkpoint_killed_mid_write_is_invisible(tmp_path: Path) -> None:
    write(tmp_path, 1)
    partial = tmp_path / "checkpoints" / f".step_0000000002.partial-{os.getpid() + 1}"
    partial.mkdir()
    (partial / "state.pt").write_bytes(b"half a checkpo")
    no_manifest = tmp_path / "checkpoints" / "step_0000000003"
    no_manifest.mkdir()
    with pytest.warns(UserWarning):
        assert latest_checkpoint(tmp_path).name == "step_0000000001"


def test_pickled_code_is_not_executed(tmp_path: Path) -> None:
    class Evil:
        def __reduce__(self) -> tuple[object, tuple[str]]:
            return (os.system, ("touch " + str(tmp_path / "pwned"),))

    path = save_checkpoint(tmp_path, 1, {"evil": Evil()})
    with pytest.raises(CheckpointError, match="safe loader"):
        load_checkpoint(path)
    assert not (tmp_path / "pwned").exists()


def test_only_the_newest_are_kept(tmp_path: Path) -> None:
    for step in range(5):
        save_checkpoint(tmp_path, step, {"s": step}, keep=2)
    assert [p.name for p in list_checkpoints(tmp_path)] == ["step_0000000003", "step_0000000004"]


def test_keep_n_never_deletes_the_checkpoint_just_written(tmp_path: Path) -> None:
    for step in (300, 600, 900):  # another run's higher steps
        write(tmp_path, step)
    written = save_checkpoint(tmp_path, 400, {"s": 400}, keep=2)
    assert written.is_dir()
    assert written in list_checkpoints(tmp_path) and len(list_checkpoints(tmp_path)) == 2


def test_checkpoints_sort_by_step_as_a_number(tmp_path: Path) -> None:
    write(tmp_path, 40)
    short = tmp_path / "checkpoints" / "step_5"  # "step_5" > "step_0000000040" as text
    os.rename(write(tmp_path, 5), short)
    assert list_checkpoints(tmp_path) == [short, tmp_path / "checkpoints" / "step_0000000040"]
    assert latest_checkpoint(tmp_path).name == "step_0000000040"


def test_stale_partials_are_removed_but_not_a_live_writers(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        root = tmp_path / "checkpoints"
        dead = root / f".step_0000000002.partial-{int(done.stdout)}"
        alive = root / f".step_0000000003.partial-{live.pid}"
        for partial in (dead, alive):
            partial.mkdir(parents=True)
            (partial / "state.pt").write_bytes(b"half")
        assert remove_stale_partials(tmp_path) == [dead]
        assert not dead.exists() and alive.exists()
    finally:
        live.kill()
        live.wait()


def test_a_full_disk_is_one_line_naming_the_path_and_keeps_earlier_checkpoints(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    earlier = write(tmp_path, 1)

    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez", full_disk)
    with pytest.raises(CheckpointError) as error:
        write(tmp_path, 2)
    message = str(error.value)
    assert "\n" not in message and "no space left" in message
    assert str(tmp_path / "checkpoints" / "step_0000000002") in message
    assert list_checkpoints(tmp_path) == [earlier]
    assert load_checkpoint(earlier)[0]["step"] == 1
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == [earlier.name]


def test_restore_newest_falls_back_past_a_checkpoint_whose_contents_are_refused(
    tmp_path: Path,
) -> None:
    write(tmp_path, 1)
    write(tmp_path, 2)

    def restore(path: Path) -> int:
        state, _ = load_checkpoint(path)
        with refused_unless_it_fits(path, "the state"):
            if state["step"] == 2:
                return int(state["missing"])  # a KeyError, as a wrong structure gives
        return int(state["step"])

    with pytest.warns(UserWarning, match=r"step_0000000002: .*does not fit \(missing 'missing'\)"):
        path, step = restore_newest(tmp_path, restore)
    assert step == 1 and path.name == "step_0000000001"
