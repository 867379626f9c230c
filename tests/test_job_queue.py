"""benchmarks/job_queue.sh, which runs issue 20's measurements two at a time."""

from __future__ import annotations

import subprocess
from pathlib import Path

QUEUE = Path(__file__).resolve().parents[1] / "benchmarks" / "job_queue.sh"


def test_each_command_gets_its_own_log_and_a_failure_fails_the_queue(tmp_path: Path) -> None:
    marks = tmp_path / "marks"
    commands = [f"echo 'run {n}' && touch {marks}-{n}" for n in range(3)] + ["exit 3"]
    stdin = "\n".join(commands) + "\n"
    argv = ["bash", str(QUEUE), str(tmp_path / "logs")]
    done = subprocess.run(argv, input=stdin, text=True, capture_output=True)
    assert done.returncode != 0  # the failing command, reported after the others ran
    assert all(Path(f"{marks}-{n}").is_file() for n in range(3))
    logs = sorted((tmp_path / "logs").iterdir())
    assert [p.name for p in logs] == ["001.log", "002.log", "003.log", "004.log"]
    assert logs[1].read_text().splitlines() == [f"$ {commands[1]}", "run 1"]
