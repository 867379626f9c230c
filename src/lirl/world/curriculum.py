"""Training worlds from a distribution that grows (issue 10 §3; Jonnarth et al. 2024).

A curriculum is data (:class:`CurriculumConfig`, saved with the run): an
ordered list of stages, each a source of worlds (random rooms, map files, or
random variants of a built-in scenario) and the goal coverage that ends an
episode there. The agent moves to the next stage once it reaches the goal
in ``promote_at`` of the last ``window`` episodes of the current one — the
"level completed" rule of rl-cpp, made statistical so it also works for
sources with infinitely many maps. ``promote = "every_map"`` is rl-cpp's rule
itself on stages of map files: each map reached its goal at least once since
the stage began (stages of random worlds keep the statistical rule). Only
episodes drawn from the current stage count: with many envs, episodes begun
before a promotion still finish on the old stage. The default curriculum ends on the
target scenario's random variants with the goal rising 0.90 → 0.95 → 0.97
→ 0.99, so the agent first learns to cover most of a map, then to finish it.

:class:`CurriculumProgress` is the stage counter the training loop owns
(and checkpoints); :class:`CurriculumEnv` is the Gymnasium env each worker
runs, told the current stage through :meth:`CurriculumEnv.set_stage` (a
``VectorEnv.call``, so sync and async vector envs both work). The robot,
sensor, observation and reward come from the run's base config in every
stage, so the observation space never changes.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, SupportsFloat, get_args

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lirl.world.config import IN_MEMORY_MAP, SCENARIO_NAMES, EnvConfig, EpisodeConfig
from lirl.world.env import CoverageEnv, Observation, fixed_map
from lirl.world.grid import GroundTruthMap
from lirl.world.rooms import EMPTY_ROOMS, FURNISHED_ROOMS, RoomSpec, generate_room
from lirl.world.scenarios import scenario_config

RL_CPP_METERS_PER_PIXEL = 0.0375
RL_CPP_ROBOT_RADIUS = 0.15
"""The rl-cpp maps are drawn for a 0.15 m robot at 0.0375 m/px; other robots see them scaled."""
NO_MAP = -1
"""``curriculum_map`` of an episode on a random world (rooms or scenario variants)."""


@dataclass(frozen=True)
class Stage:
    """One level: where its worlds come from and the coverage that ends an episode.

    Exactly one source: ``rooms`` (random rooms), ``scenario`` (random variants
    of office / warehouse / outdoor) or ``maps`` (files, at ``meters_per_pixel``).
    Episodes on rooms and map files are capped at ``time_factor`` times the
    ideal coverage time of the map (free area ÷ (swath · v_max)); scenario
    stages keep the base config's cap.
    """

    name: str
    goal_coverage: float = 0.9
    rooms: RoomSpec | None = None
    scenario: str | None = None
    maps: tuple[str, ...] = ()
    meters_per_pixel: float | None = None
    time_factor: float = 4.0

    def __post_init__(self) -> None:
        sources = [self.rooms is not None, self.scenario is not None, bool(self.maps)]
        if sum(sources) != 1:
            raise ValueError(
                f"curriculum stage {self.name!r} needs exactly one of rooms, scenario or maps"
            )
        if not 0 < self.goal_coverage <= 1:
            raise ValueError(
                f"curriculum stage {self.name!r}: goal_coverage must be in (0, 1], "
                f"got {self.goal_coverage!r}"
            )
        if self.scenario is not None and self.scenario not in SCENARIO_NAMES:
            raise ValueError(
                f"curriculum stage {self.name!r}: scenario must be one of "
                f"{list(SCENARIO_NAMES)}, got {self.scenario!r}"
            )
        if self.maps and not (self.meters_per_pixel or 0) > 0:
            raise ValueError(
                f"curriculum stage {self.name!r}: maps need a positive meters_per_pixel"
            )
        if not self.time_factor > 1:
            raise ValueError(
                f"curriculum stage {self.name!r}: time_factor must be > 1, got {self.time_factor!r}"
            )


Promotion = Literal["rate", "every_map"]
PROMOTION_RULES: tuple[Promotion, ...] = get_args(Promotion)
Draw = Literal["random", "in_turn"]
DRAWS: tuple[Draw, ...] = get_args(Draw)


@dataclass(frozen=True)
class CurriculumConfig:
    """The stages in order, the promotion rule and how a stage of map files picks each
    episode's map (``draw``: at random, or ``"in_turn"``, rl-cpp's: one after another from
    a random first, per env); saved with the run."""

    stages: tuple[Stage, ...]
    window: int = 20
    promote_at: float = 0.8
    promote: Promotion = "rate"
    draw: Draw = "random"

    def __post_init__(self) -> None:
        if not self.stages:
            raise ValueError("a curriculum needs at least one stage")
        if not isinstance(self.window, int) or self.window < 1:
            raise ValueError(f"curriculum.window must be a positive integer, got {self.window!r}")
        if not 0 < self.promote_at <= 1:
            raise ValueError(f"curriculum.promote_at must be in (0, 1], got {self.promote_at!r}")
        if self.promote not in PROMOTION_RULES:
            raise ValueError(
                f"curriculum.promote must be one of {list(PROMOTION_RULES)}, got {self.promote!r}"
            )
        if self.draw not in DRAWS:
            raise ValueError(f"curriculum.draw must be one of {list(DRAWS)}, got {self.draw!r}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CurriculumConfig:
        unknown = set(data) - {"stages", "window", "promote_at", "promote", "draw"}
        if unknown:
            raise ValueError(f"curriculum: unknown keys {sorted(unknown)}")
        stages = []
        for item in data.get("stages", ()):
            values = dict(item)
            if values.get("rooms") is not None:
                values["rooms"] = RoomSpec(**values["rooms"])
            values["maps"] = tuple(values.get("maps", ()))
            try:
                stages.append(Stage(**values))
            except TypeError as error:
                raise ValueError(f"curriculum stage {values.get('name')!r}: {error}") from None
        rest = {k: v for k, v in data.items() if k != "stages"}
        return cls(stages=tuple(stages), **rest)


def default_curriculum(base: EnvConfig, maps_dir: str | Path | None = None) -> CurriculumConfig:
    """Empty rooms, furnished rooms, optional map files, then the target with a rising goal.

    The target is the base config's scenario (random variants) or its map
    file. ``maps_dir`` adds every ``train_*.png`` in it (the rl-cpp training
    maps), in name order, scaled so the map looks to this robot as it looks
    to rl-cpp's.
    """
    stages = [
        Stage("empty rooms", rooms=EMPTY_ROOMS),
        Stage("furnished rooms", rooms=FURNISHED_ROOMS),
    ]
    if maps_dir is not None:
        files = sorted(str(p.resolve()) for p in Path(maps_dir).glob("train_*.png"))
        if not files:
            raise ValueError(f"curriculum maps: no train_*.png in {str(maps_dir)!r}")
        scale = RL_CPP_METERS_PER_PIXEL * base.robot.radius / RL_CPP_ROBOT_RADIUS
        stages.append(Stage("map files", maps=tuple(files), meters_per_pixel=scale))
    for goal in (0.9, 0.95, 0.97, 0.99):
        if base.map_path is not None:
            target = Stage(
                f"target map, goal {goal:.2f}",
                goal_coverage=goal,
                maps=(base.map_path,),
                meters_per_pixel=base.meters_per_pixel,
            )
        else:
            target = Stage(
                f"{base.scenario} variants, goal {goal:.2f}",
                goal_coverage=goal,
                scenario=base.scenario,
            )
        stages.append(target)
    return CurriculumConfig(tuple(stages))


@dataclass
class CurriculumProgress:
    """Which stage the agent is in, its recent successes there and the maps it has finished."""

    config: CurriculumConfig
    stage: int = 0
    recent: deque[bool] = field(default_factory=deque)
    completed: set[int] = field(default_factory=set)

    def record(self, reached_goal: bool, stage: int, map_index: int) -> bool:
        """Count one finished episode of ``stage`` (``map_index`` its map in that stage's
        list, ``NO_MAP`` on a random world); True when this promotes the agent to the next
        stage."""
        if stage != self.stage:
            return False  # begun before the last promotion: not evidence about this stage
        self.recent.append(bool(reached_goal))
        while len(self.recent) > self.config.window:
            self.recent.popleft()
        if reached_goal and map_index != NO_MAP:
            self.completed.add(map_index)
        if self.stage < len(self.config.stages) - 1 and self._stage_done():
            self.stage += 1
            self.recent.clear()
            self.completed.clear()
            return True
        return False

    def _stage_done(self) -> bool:
        maps = self.config.stages[self.stage].maps
        if self.config.promote == "every_map" and maps:
            return self.completed >= set(range(len(maps)))
        full = len(self.recent) == self.config.window
        return full and self.success_rate >= self.config.promote_at

    @property
    def success_rate(self) -> float:
        return sum(self.recent) / len(self.recent) if self.recent else 0.0

    def state_dict(self) -> dict[str, Any]:
        return {
            "stage": self.stage,
            "recent": list(self.recent),
            "completed": sorted(self.completed),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        stage = int(state["stage"])
        if not 0 <= stage < len(self.config.stages):
            raise ValueError(
                f"curriculum state names stage {stage}, but the curriculum has "
                f"{len(self.config.stages)} stages"
            )
        self.stage = stage
        self.recent = deque(bool(v) for v in state["recent"])
        self.completed = {int(i) for i in state.get("completed", ())}  # absent before `promote`


class CurriculumEnv(gym.Env[Observation, NDArray[np.float32]]):
    """A coverage env whose every episode is drawn from the current curriculum stage."""

    metadata = CoverageEnv.metadata

    def __init__(
        self,
        base: EnvConfig,
        curriculum: CurriculumConfig,
        stage: int = 0,
        render_mode: str | None = None,
    ) -> None:
        self.base = base
        self.curriculum = curriculum
        self.render_mode = render_mode
        probe = CoverageEnv(base)
        self.observation_space = probe.observation_space
        self.action_space = probe.action_space
        self._fixed: dict[tuple[int, int], CoverageEnv] = {}
        self._env: CoverageEnv | None = None
        self.stage = 0
        self._episode_stage = 0
        self._episode_map = NO_MAP
        self._next_map: dict[int, int] = {}  # per stage, with draw = "in_turn"
        self.set_stage(stage)

    def set_stage(self, stage: int) -> None:
        """Draw later episodes from ``stage`` (the one running is not interrupted)."""
        if not 0 <= stage < len(self.curriculum.stages):
            raise ValueError(
                f"curriculum stage must be in [0, {len(self.curriculum.stages)}), got {stage!r}"
            )
        self.stage = stage

    @property
    def env(self) -> CoverageEnv:
        """The coverage env of the running episode (planners read its ``world``)."""
        if self._env is None:
            raise RuntimeError("call reset() before using the environment")
        return self._env

    @property
    def world(self) -> Any:
        return self.env.world

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        self._env = self._draw(self.curriculum.stages[self.stage])
        self._episode_stage = self.stage  # a promotion mid-episode does not relabel it
        obs, info = self._env.reset(seed=int(self.np_random.integers(2**31)), options=options)
        return obs, self._labelled(info)

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._labelled(info)

    def _labelled(self, info: dict[str, Any]) -> dict[str, Any]:
        """The episode's stage, its map there and whether it reached that stage's goal
        (a terminal collision, with ``episode.end_on_collision``, does not)."""
        goal = self.curriculum.stages[self._episode_stage].goal_coverage
        return {
            **info,
            "curriculum_stage": self._episode_stage,
            "curriculum_map": self._episode_map,
            "curriculum_goal_reached": info["coverage"] >= goal,
        }

    def render(self) -> NDArray[np.uint8] | None:
        return self.env.render()

    def _draw(self, stage: Stage) -> CoverageEnv:
        episode = dataclasses.replace(self.base.episode, goal_coverage=stage.goal_coverage)
        self._episode_map = NO_MAP
        if stage.rooms is not None:
            truth = generate_room(
                self.np_random, self.base.cell_size, self.base.robot.radius, stage.rooms
            )
            config = dataclasses.replace(
                self.base,
                scenario=IN_MEMORY_MAP,
                map_seed=None,
                map_path=None,
                start_pose=None,
                changes=(),
                episode=self._capped(episode, stage, truth),
            )
            return CoverageEnv(config, render_mode=self.render_mode, ground_truth=truth)
        index = self._map_index(stage) if stage.maps else 0
        if stage.maps:
            self._episode_map = index
        key = (self.stage, index)
        if key not in self._fixed:
            self._fixed[key] = self._fixed_env(stage, index, episode)
        return self._fixed[key]

    def _map_index(self, stage: Stage) -> int:
        """This episode's map of the current stage's files, as ``curriculum.draw`` says; the
        turn is not checkpointed (a resumed env starts its turn afresh)."""
        count = len(stage.maps)
        if self.curriculum.draw == "random":
            return int(self.np_random.integers(count))
        if self.stage not in self._next_map:
            self._next_map[self.stage] = int(self.np_random.integers(count))
        index = self._next_map[self.stage]
        self._next_map[self.stage] = (index + 1) % count
        return index

    def _fixed_env(self, stage: Stage, index: int, episode: EpisodeConfig) -> CoverageEnv:
        if stage.scenario is not None:
            config = dataclasses.replace(
                scenario_config(stage.scenario),
                map_seed=None,
                cell_size=self.base.cell_size,  # the grid the observation is read at
                robot=self.base.robot,
                lidar=self.base.lidar,
                coverage=self.base.coverage,
                observation=self.base.observation,
                reward=self.base.reward,
                episode=episode,
            )
            return CoverageEnv(config, render_mode=self.render_mode)
        scale = float(stage.meters_per_pixel or 0.0)
        config = dataclasses.replace(
            self.base,
            scenario="mapfile",
            map_seed=None,
            map_path=stage.maps[index],
            meters_per_pixel=scale,
            cell_size=scale,
            start_pose=None,
            changes=(),
        )
        truth = fixed_map(config)  # the env's own loader: cached, and bounded by max_map_cells
        assert truth is not None
        config = dataclasses.replace(config, episode=self._capped(episode, stage, truth))
        return CoverageEnv(config, render_mode=self.render_mode, ground_truth=truth)

    def _capped(self, episode: EpisodeConfig, stage: Stage, truth: GroundTruthMap) -> EpisodeConfig:
        free_area = float((~truth.obstacles).sum()) * truth.cell_size**2
        max_time = max(stage.time_factor * self.base.ideal_time(free_area), 10 * episode.dt)
        return dataclasses.replace(
            episode,
            max_time=max_time,
            max_stall_time=min(episode.max_stall_time, max(max_time / 4, 10 * episode.dt)),
        )
