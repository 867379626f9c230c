"""An experiment folder's ``experiment.json``: every experiment run into it, and each run.

One folder may serve several experiments (``fig4`` first, ``table3`` later, or ``all``),
whose trials it shares: the manifest names each of them with its trials, so the report
covers their union and no later run hides an earlier one. All its experiments share one
scale: a trial's id does not name its scale, so a ``smoke`` trial in a ``small`` folder
would pass for a finished ``small`` one, and such a run is refused before it writes.
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lirl.experiments.trial import code_version

FILE = "experiment.json"


@dataclass
class Manifest:
    """What was asked of a folder: its scale, each experiment's trials, each run's start."""

    scale: str
    experiments: dict[str, list[str]] = field(default_factory=dict)  # name → trial ids
    seeds: dict[str, int | None] = field(default_factory=dict)  # name → its --seeds
    machine: str = ""
    runs: list[dict[str, Any]] = field(default_factory=list)

    @property
    def trials(self) -> list[str]:
        """Every experiment's trial ids, each once, in the order first asked."""
        return list(dict.fromkeys(t for ids in self.experiments.values() for t in ids))

    def commands(self) -> list[str]:
        return [
            f"lirl experiment run {name} --scale {self.scale}"
            + (f" --seeds {self.seeds[name]}" if self.seeds.get(name) else "")
            for name in self.experiments
        ]

    def to_dict(self) -> dict[str, Any]:
        return {
            "scale": self.scale,
            "experiments": {
                name: {"seeds": self.seeds.get(name), "trials": ids}
                for name, ids in self.experiments.items()
            },
            "machine": self.machine,
            "runs": self.runs,
        }


def read_manifest(out: Path) -> Manifest:
    """The manifest of ``out``; a clear error where no run wrote one or it is unreadable."""
    path = out / FILE
    if not path.is_file():
        raise ValueError(f"{out}: no {FILE}, so no `lirl experiment run` wrote here")
    try:
        data = json.loads(path.read_text())
        if "experiments" not in data:  # written before a folder named all its experiments
            data["experiments"] = {data["experiment"]: data}
        asked = data["experiments"]
        return Manifest(
            scale=data["scale"],
            experiments={name: list(e["trials"]) for name, e in asked.items()},
            seeds={name: e.get("seeds") for name, e in asked.items()},
            machine=data.get("machine", ""),
            runs=list(data.get("runs", [])),
        )
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: not an experiment manifest ({error!r})") from error


def record_run(out: Path, name: str, scale: str, seeds: int | None, ids: list[str]) -> Manifest:
    """Add this run of ``name`` to the manifest of ``out`` (written whole, then renamed, so
    a kill leaves the old one); refused when the folder's trials are of another scale."""
    manifest = read_manifest(out) if (out / FILE).is_file() else Manifest(scale=scale)
    if manifest.scale != scale:
        raise ValueError(
            f"{out} holds --scale {manifest.scale} trials, and trial ids do not name their "
            f"scale: run --scale {scale} into another --out"
        )
    manifest.experiments[name] = ids
    manifest.seeds[name] = seeds
    manifest.machine = f"{platform.machine()}, {os.cpu_count()} cores, {platform.platform()}"
    manifest.runs.append({"experiment": name, "started": time.strftime("%Y-%m-%d %H:%M:%S"),
                          "load": os.getloadavg()[0], "code": code_version()})  # fmt: skip
    temporary = out / f"{FILE}.tmp"
    temporary.write_text(json.dumps(manifest.to_dict(), indent=2))
    temporary.replace(out / FILE)
    return manifest
