"""Typed, validated configuration of the coverage world (paper §3.1, §4.1).

Config is data: every part of the world has one frozen dataclass whose
defaults come from the paper or from the scenario presets in
:mod:`lirl.world.scenarios`, validated on construction so that a bad value
fails loudly where it was written, not deep inside a kernel.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

CoverageMode = Literal["mowing", "exploration"]
ChangeKind = Literal["add", "remove"]
ShapeKind = Literal["rectangle", "disc"]
SCENARIO_NAMES = ("office", "warehouse", "outdoor")
IN_MEMORY_MAP = "in-memory"
"""The scenario label of a world whose map is handed to ``CoverageEnv(ground_truth=...)``
(the curriculum's generated rooms) rather than generated or read from a file."""

MAX_MAP_CELLS = 16_000_000
"""Default refusal limit on a map's cells (4000×4000): a world keeps about a dozen arrays
the map's size, so a 12000² map took 6.6 GB (issue 9 §5). ``max_map_cells`` raises it."""

TIME_CAP_FACTOR = 8.0
TIME_CAP_FLOOR = 3600.0
"""``episode.max_time = None`` caps an episode at TIME_CAP_FACTOR × the ideal coverage time of
the map's reachable area, never under TIME_CAP_FLOOR seconds (the fixed cap it replaces)."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


_D = TypeVar("_D")


def path_value(config: Any, path: str) -> Any:
    """The field at a dotted ``path`` of a (nested) dataclass: ``"cell_size"``,
    ``"lidar.max_range"``, ``"sac.batch_size"``; :func:`replace_paths` sets one."""
    value = config
    for part in path.split("."):
        value = getattr(value, part)
    return value


def replace_paths(config: _D, changes: Mapping[str, Any]) -> _D:
    """``config`` (a frozen dataclass) with each ``"field"`` or ``"section.field"`` set,
    rebuilt through the dataclasses so every value is validated as if written in code."""
    top: dict[str, Any] = {}
    sections: dict[str, dict[str, Any]] = {}
    for path, value in changes.items():
        section, _, name = path.rpartition(".")
        if section:
            sections.setdefault(section, {})[name] = value
        else:
            top[name] = value
    for section, fields in sections.items():
        top[section] = dataclasses.replace(getattr(config, section), **fields)
    return dataclasses.replace(config, **top)  # type: ignore[type-var]


def _positive(name: str, value: float) -> None:
    _require(
        isinstance(value, int | float) and math.isfinite(value) and value > 0,
        f"{name} must be a positive finite number, got {value!r}",
    )


def _non_negative(name: str, value: float) -> None:
    _require(
        isinstance(value, int | float) and math.isfinite(value) and value >= 0,
        f"{name} must be a non-negative finite number, got {value!r}",
    )


@dataclass(frozen=True)
class RobotConfig:
    """A disc robot with unicycle kinematics; actions scale (v_max, ω_max) (§3.1.2)."""

    radius: float = 0.5
    tool_radius: float = 0.5
    max_linear_speed: float = 2.0
    max_angular_speed: float = 2.0

    def __post_init__(self) -> None:
        _positive("robot.radius", self.radius)
        _positive("robot.tool_radius", self.tool_radius)
        _positive("robot.max_linear_speed", self.max_linear_speed)
        _positive("robot.max_angular_speed", self.max_angular_speed)
        _require(
            self.tool_radius <= self.radius,
            f"robot.tool_radius ({self.tool_radius}) must not exceed robot.radius "
            f"({self.radius}): the tool is mounted under the body",
        )


@dataclass(frozen=True)
class LidarConfig:
    """A planar lidar; ``beams`` rays build the map, ``observed_beams`` enter the observation."""

    beams: int = 96
    observed_beams: int = 32
    field_of_view: float = 2 * math.pi
    max_range: float = 10.0
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        _require(
            isinstance(self.beams, int) and self.beams >= 1,
            f"lidar.beams must be a positive integer, got {self.beams!r}",
        )
        _require(
            isinstance(self.observed_beams, int) and 1 <= self.observed_beams <= self.beams,
            f"lidar.observed_beams must be an integer in [1, lidar.beams={self.beams}], "
            f"got {self.observed_beams!r}",
        )
        _require(
            isinstance(self.beams, int) and self.beams % self.observed_beams == 0,
            f"lidar.beams ({self.beams}) must be a multiple of lidar.observed_beams "
            f"({self.observed_beams}) so the observed rays are evenly spaced",
        )
        _positive("lidar.field_of_view", self.field_of_view)
        _require(
            self.field_of_view <= 2 * math.pi + 1e-9,
            f"lidar.field_of_view must be at most 2π, got {self.field_of_view}",
        )
        _positive("lidar.max_range", self.max_range)
        _non_negative("lidar.noise_std", self.noise_std)


@dataclass(frozen=True)
class CoverageConfig:
    """What counts as covered: the tool's footprint (mowing) or what the sensor sees."""

    mode: CoverageMode = "mowing"
    sensing_range: float = 5.0

    def __post_init__(self) -> None:
        _require(
            self.mode in ("mowing", "exploration"),
            f"coverage.mode must be 'mowing' or 'exploration', got {self.mode!r}",
        )
        _positive("coverage.sensing_range", self.sensing_range)


STALL_CLOCK = "stall_clock"  # the observation key ObservationConfig.stall_clock adds


@dataclass(frozen=True)
class ObservationConfig:
    """Multi-scale egocentric maps (§3.1.1, Fig. 2): m scales of size×size, side d_i = s·d_{i-1}.

    ``cells_per_pixel`` is how many grid cells one finest-scale pixel spans a
    side; ``None`` picks the smallest power of two that lets the coarsest
    scale reach across the whole map from any pose.

    ``stall_clock`` (ours, off by default) adds the observation ``stall_clock``: the
    seconds since the robot last covered new ground over this many, capped at 1. The maps
    show what is covered, not for how long nothing new has been, so without it a policy
    circling over covered ground cannot tell that it has been circling (and a
    ``reward.stall_penalty`` is a cost it cannot see coming).
    """

    scales: int = 4
    scale_factor: int = 4
    size: int = 32
    cells_per_pixel: int | None = None
    stall_clock: float | None = None

    def __post_init__(self) -> None:
        _require(
            isinstance(self.scales, int) and self.scales >= 1,
            f"observation.scales must be a positive integer, got {self.scales!r}",
        )
        _require(
            isinstance(self.scale_factor, int) and self.scale_factor >= 2,
            f"observation.scale_factor must be an integer >= 2, got {self.scale_factor!r}",
        )
        _require(
            isinstance(self.size, int) and self.size >= 4,
            f"observation.size must be an integer >= 4, got {self.size!r}",
        )
        _require(
            self.cells_per_pixel is None
            or (isinstance(self.cells_per_pixel, int) and self.cells_per_pixel >= 1),
            f"observation.cells_per_pixel must be None or a positive integer, "
            f"got {self.cells_per_pixel!r}",
        )
        if self.stall_clock is not None:
            _require(
                not isinstance(self.stall_clock, bool),
                "observation.stall_clock is a number of seconds (such as 60), not true/false",
            )
            _positive("observation.stall_clock", self.stall_clock)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of R = λ_area·R_area + λ_TV·R_TV − collision − step (§3.1.3), − stall (ours).

    λ_TV = 0.5 keeps |R_TV| below |R_area| on average: driving straight into
    unknown area earns 1 − 0.5, driving along a covered lane earns 1, and
    standing still earns 0, so standing still is never optimal.
    """

    area_weight: float = 1.0
    tv_weight: float = 0.5
    collision_penalty: float = 10.0
    step_penalty: float = 0.0
    # Ours (issue 20 §3): a collision's penalty as this share of all the area reward the
    # map holds (R_area summed over its reachable area), instead of collision_penalty, so
    # a collision costs the same share on a 5 m room and on a 50 m office.
    collision_penalty_share: float | None = None
    # Ours (issue 20 §2): this much per step once nothing new has been covered for
    # stall_after seconds, so a policy circling over covered ground pays for it instead of
    # earning a free zero until the stall limit ends the episode.
    stall_penalty: float = 0.0
    stall_after: float = 30.0

    def __post_init__(self) -> None:
        _positive("reward.area_weight", self.area_weight)
        _non_negative("reward.tv_weight", self.tv_weight)
        _non_negative("reward.collision_penalty", self.collision_penalty)
        _non_negative("reward.step_penalty", self.step_penalty)
        if self.collision_penalty_share is not None:
            _non_negative("reward.collision_penalty_share", self.collision_penalty_share)
        _non_negative("reward.stall_penalty", self.stall_penalty)
        _positive("reward.stall_after", self.stall_after)


@dataclass(frozen=True)
class EpisodeConfig:
    """Time step and the ends of an episode (termination at goal, truncation otherwise).

    ``max_time = None`` scales the cap with the map (see :meth:`EnvConfig.scaled_time_cap`), so a
    large map is never cut off before a good controller could finish it.
    """

    dt: float = 0.5
    goal_coverage: float = 0.99
    max_time: float | None = 3600.0
    max_stall_time: float = 300.0
    # Ours (issue 20 §3): a collision ends the episode (terminated), so what the robot
    # would have covered after it is lost: a training setting.
    end_on_collision: bool = False

    def __post_init__(self) -> None:
        _positive("episode.dt", self.dt)
        _require(
            isinstance(self.goal_coverage, int | float) and 0 < self.goal_coverage <= 1,
            f"episode.goal_coverage must be in (0, 1], got {self.goal_coverage!r}",
        )
        if self.max_time is not None:
            _positive("episode.max_time", self.max_time)
        _positive("episode.max_stall_time", self.max_stall_time)
        _require(
            isinstance(self.end_on_collision, bool),
            f"episode.end_on_collision must be true or false, got {self.end_on_collision!r}",
        )


@dataclass(frozen=True)
class ObstacleChange:
    """An obstacle added or removed at a simulated time (adaptability study, §4.3.3).

    ``rectangle`` spans ``(x, y, width, height)`` from its lower corner;
    ``disc`` is ``(x, y, radius)``. All in metres.
    """

    time: float
    kind: ChangeKind
    shape: ShapeKind
    geometry: tuple[float, ...]

    def __post_init__(self) -> None:
        _non_negative("change.time", self.time)
        _require(
            self.kind in ("add", "remove"),
            f"change.kind must be 'add' or 'remove', got {self.kind!r}",
        )
        expected = {"rectangle": 4, "disc": 3}.get(self.shape)
        _require(
            expected is not None,
            f"change.shape must be 'rectangle' or 'disc', got {self.shape!r}",
        )
        _require(
            len(self.geometry) == expected
            and all(isinstance(v, int | float) and math.isfinite(v) for v in self.geometry),
            f"change.geometry of a {self.shape} needs {expected} finite numbers, "
            f"got {self.geometry!r}",
        )
        _require(
            all(v > 0 for v in self.geometry[2:]),
            f"change.geometry sizes must be positive, got {self.geometry!r}",
        )


SECTIONS: dict[str, type] = {
    "robot": RobotConfig,
    "lidar": LidarConfig,
    "coverage": CoverageConfig,
    "observation": ObservationConfig,
    "reward": RewardConfig,
    "episode": EpisodeConfig,
}
"""The nested parts of an :class:`EnvConfig`, by field name."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines one coverage world; saved with every result.

    The map comes from ``scenario`` (a built-in generator, fixed by
    ``map_seed``; ``None`` draws a fresh variant at every reset, for
    training) or from ``map_path`` (PNG or ``.npy``) at ``meters_per_pixel``.
    Maps of more than ``max_map_cells`` cells (file pixels or world cells) are
    refused before they are read.
    """

    scenario: str = "office"
    map_seed: int | None = None
    map_path: str | None = None
    meters_per_pixel: float | None = None
    cell_size: float = 0.1
    start_pose: tuple[float, float, float] | None = None
    robot: RobotConfig = field(default_factory=RobotConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    coverage: CoverageConfig = field(default_factory=CoverageConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    changes: tuple[ObstacleChange, ...] = ()
    max_map_cells: int = MAX_MAP_CELLS
    # Side of a generated scenario map in metres; None: its family's (office 50, warehouse
    # 100, outdoor 200 m, §4.1). Smaller worlds of the same generator, for small budgets.
    map_size: float | None = None

    def __post_init__(self) -> None:
        if self.map_path is None:
            _require(
                self.scenario in (*SCENARIO_NAMES, IN_MEMORY_MAP),
                f"scenario must be one of {list(SCENARIO_NAMES)} or a map file, "
                f"got {self.scenario!r}",
            )
        else:
            _require(
                self.meters_per_pixel is not None,
                f"meters_per_pixel is required with map_path={self.map_path!r}",
            )
            _positive("meters_per_pixel", float(self.meters_per_pixel or 0.0))
        _positive("cell_size", self.cell_size)
        if self.start_pose is not None:
            _require(
                len(self.start_pose) == 3
                and all(isinstance(v, int | float) and math.isfinite(v) for v in self.start_pose),
                f"start_pose must be three finite numbers (x, y, theta), got {self.start_pose!r}",
            )
        _require(
            self.map_seed is None or isinstance(self.map_seed, int),
            f"map_seed must be an integer or None, got {self.map_seed!r}",
        )
        _require(
            isinstance(self.max_map_cells, int)
            and not isinstance(self.max_map_cells, bool)
            and self.max_map_cells > 0,
            f"max_map_cells must be a positive integer, got {self.max_map_cells!r}",
        )
        if self.map_size is not None:
            _positive("map_size", self.map_size)

    @property
    def swath_width(self) -> float:
        """Width of the strip one straight pass covers: 2·r_c, or 2·sensing range."""
        if self.coverage.mode == "mowing":
            return 2.0 * self.robot.tool_radius
        return 2.0 * self.coverage.sensing_range

    def area_reward(self, new_area: Any) -> Any:
        """R_area of §3.1.3 for ``new_area`` m² newly covered in one step (a float or an
        array): λ_area · A_new / (swath · v_max · Δt), so a straight pass into unknown
        area earns λ_area per step."""
        speed, dt = self.robot.max_linear_speed, self.episode.dt
        return self.reward.area_weight * new_area / (self.swath_width * speed * dt)

    def ideal_time(self, area: float) -> float:
        """Seconds to cover ``area`` m² at full speed without overlap: area ÷ (swath · v_max).

        The lower bound of every controller; the evaluation's T95 ÷ bound uses the same one.
        """
        return area / (self.swath_width * self.robot.max_linear_speed)

    def scaled_time_cap(self, reachable_area: float) -> float:
        """The time cap of ``episode.max_time = None`` for a map of this reachable area (m²)."""
        return max(TIME_CAP_FLOOR, TIME_CAP_FACTOR * self.ideal_time(reachable_area))

    @classmethod
    def from_map_file(
        cls, path: str | Path, meters_per_pixel: float, **overrides: Any
    ) -> EnvConfig:
        """A map file at its own resolution, with the small indoor robot of ``MAP_FILE_ROBOT``.

        The rl-cpp maps (0.0375 m per pixel, rooms of a few metres) are drawn
        for a vacuum-cleaner-sized robot, not for the office preset's scrubber.
        Map files range from 5 m to 36 m and more, so the time cap scales with
        the map (``MAP_FILE_EPISODE``).
        """
        values: dict[str, Any] = {
            "scenario": "mapfile",
            "map_seed": None,
            "map_path": str(path),
            "meters_per_pixel": meters_per_pixel,
            "cell_size": meters_per_pixel,
            "robot": MAP_FILE_ROBOT,
            "lidar": MAP_FILE_LIDAR,
            "episode": MAP_FILE_EPISODE,
        }
        values.update(overrides)
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EnvConfig:
        """Inverse of :meth:`to_dict`, for configs saved with results and checkpoints."""
        values = dict(data)
        for key, kind in SECTIONS.items():
            if key in values and isinstance(values[key], dict):
                values[key] = kind(**values[key])
        values["changes"] = tuple(
            ObstacleChange(**{**c, "geometry": tuple(c["geometry"])})
            for c in values.get("changes", ())
        )
        if values.get("start_pose") is not None:
            values["start_pose"] = tuple(values["start_pose"])
        return cls(**values)


MAP_FILE_ROBOT = RobotConfig(
    radius=0.15, tool_radius=0.15, max_linear_speed=0.5, max_angular_speed=2.0
)
MAP_FILE_LIDAR = LidarConfig(beams=96, observed_beams=32, max_range=4.0)
MAP_FILE_EPISODE = EpisodeConfig(max_time=None)
