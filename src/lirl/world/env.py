"""``CoverageEnv``: coverage path planning in an unknown area as a Gymnasium environment (§3.1).

A disc robot with unicycle kinematics covers the free space of a map it
discovers with a lidar. The observation is the multi-scale egocentric
coverage / known-obstacle / frontier maps plus normalized lidar depths; the
reward is newly covered area plus the incremental total-variation term.
"""

from __future__ import annotations

import bisect
import dataclasses
import functools
import math
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from lirl.world import kernels, scenarios
from lirl.world.config import IN_MEMORY_MAP, STALL_CLOCK, EnvConfig
from lirl.world.grid import GroundTruthMap, load_map
from lirl.world.scenarios import scenario_config
from lirl.world.state import World, map_facts

Observation = dict[str, Any]
REWARD_TERMS = ("reward_area", "reward_tv", "reward_collision", "reward_step", "reward_stall")


class CoverageEnv(gym.Env[Observation, NDArray[np.float32]]):
    """Coverage of an unknown 2D area by a lidar-equipped disc robot.

    Actions are (v / v_max, ω / ω_max) in [-1, 1]² (§3.1.2); out-of-range
    values are clipped and NaN or infinite values raise ``ValueError``.
    ``env.world`` exposes the robot's knowledge for classical planners.
    ``ground_truth`` gives the map in memory instead of from the config's
    scenario or file (the curriculum's generated rooms); its cell size must be
    the config's.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        ground_truth: GroundTruthMap | None = None,
    ) -> None:
        config = config if config is not None else scenario_config("office")
        if ground_truth is not None and not math.isclose(ground_truth.cell_size, config.cell_size):
            raise ValueError(
                f"ground_truth cell size {ground_truth.cell_size} differs from the config's "
                f"cell_size {config.cell_size}"
            )
        self._fixed_map = ground_truth or fixed_map(config)
        if self._fixed_map is None and config.scenario == IN_MEMORY_MAP:
            raise ValueError(f"scenario {IN_MEMORY_MAP!r} needs the map as ground_truth")
        self.config = with_time_cap(config, self._fixed_map)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        obs = self.config.observation
        self._maps_shape = (obs.scales * kernels.CHANNELS, obs.size, obs.size)
        observed: dict[str, spaces.Space[Any]] = {
            "maps": spaces.Box(0, 255, self._maps_shape, dtype=np.uint8),
            "lidar": spaces.Box(0.0, 1.0, (self.config.lidar.observed_beams,), dtype=np.float32),
        }
        if obs.stall_clock is not None:
            observed[STALL_CLOCK] = spaces.Box(0.0, 1.0, (1,), dtype=np.float32)
        self.observation_space = spaces.Dict(observed)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        self._changes = sorted(self.config.changes, key=lambda change: change.time)
        self._change_times = [change.time for change in self._changes]
        self._world: World | None = None
        self.path: list[tuple[float, float]] = []

    # --- Gymnasium API -------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start an episode; ``options={"start_pose": (x, y, θ)}`` overrides the start."""
        super().reset(seed=seed)
        config = self.config
        truth = self._fixed_map or scenarios.generate(
            config.scenario,
            int(self.np_random.integers(2**31)),
            config.cell_size,
            config.max_map_cells,
            config.map_size,
        )
        start = (options or {}).get("start_pose", config.start_pose)
        self._world = World(config, truth, start, self.np_random)
        self._max_time = time_cap(config, truth)
        share = config.reward.collision_penalty_share
        self._collision_penalty = (
            config.reward.collision_penalty
            if share is None
            else share * config.area_reward(self._world.reachable_area)
        )
        self._next_change = 0
        self._last_progress_time = 0.0
        self.path = [(self._world.pose[0], self._world.pose[1])]
        return self._observation(), self._info(False, 0.0, dict.fromkeys(REWARD_TERMS, 0.0))

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        world = self.world
        action = np.asarray(action)  # no copy for an array: the common case stays cheap
        if action.shape != (2,):
            raise ValueError(f"action must have 2 components (v, ω), got shape {action.shape}")
        if action.dtype.kind not in "biuf":  # object, complex, strings: not a speed and a turn
            raise ValueError(f"action must be real numbers, got dtype {action.dtype}")
        # Plain floats: NumPy's per-call overhead on a 2-vector is most of a step's Python time.
        forward, turn = float(action[0]), float(action[1])
        if not (math.isfinite(forward) and math.isfinite(turn)):
            raise ValueError(f"action must be finite, got {[forward, turn]}")
        forward, turn = min(max(forward, -1.0), 1.0), min(max(turn, -1.0), 1.0)
        self._apply_due_changes()
        robot, episode, reward = self.config.robot, self.config.episode, self.config.reward
        dt = episode.dt
        outcome = world.advance(
            forward * robot.max_linear_speed, turn * robot.max_angular_speed, dt
        )
        self.path.append((world.pose[0], world.pose[1]))
        new_area = outcome.new_cells * world.cell_area
        # §3.1.3: R_area = λ_area·A_new / (2 r v_max Δt); R_TV = −λ_TV·ΔTV / (2 v_max Δt).
        r_area = self.config.area_reward(new_area)
        r_tv = (
            -reward.tv_weight
            * outcome.tv_delta
            * world.cell_size
            / (2.0 * robot.max_linear_speed * dt)
        )
        if outcome.new_cells > 0:
            self._last_progress_time = world.sim_time
        stalled_for = world.sim_time - self._last_progress_time
        rewards = {
            "reward_area": r_area,
            "reward_tv": r_tv,
            "reward_collision": -self._collision_penalty if outcome.collided else 0.0,
            "reward_step": -reward.step_penalty,
            "reward_stall": -reward.stall_penalty
            if stalled_for >= reward.stall_after - 1e-9
            else 0.0,
        }
        terminated = world.coverage >= episode.goal_coverage or (
            episode.end_on_collision and outcome.collided
        )
        truncated = not terminated and (
            world.sim_time >= self._max_time - 1e-9 or stalled_for >= episode.max_stall_time - 1e-9
        )
        info = self._info(outcome.collided, new_area, rewards)
        return self._observation(), sum(rewards.values()), terminated, truncated, info

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array":
            return None
        from lirl.world.render import draw_frame  # matplotlib only when drawn

        return draw_frame(self.world, self.path, self.config.lidar)

    # --- helpers -------------------------------------------------------------------
    @property
    def episode_time_cap(self) -> float:
        """Simulated seconds the running episode may last (resolved for its map)."""
        return self._max_time

    @property
    def world(self) -> World:
        if self._world is None:
            raise RuntimeError("call reset() before using the environment")
        return self._world

    def _apply_due_changes(self) -> None:
        world = self.world
        due = bisect.bisect_right(self._change_times, world.sim_time + 1e-9)
        while self._next_change < due:
            world.apply_change(self._changes[self._next_change])
            self._next_change += 1

    def _observation(self) -> Observation:
        world = self.world
        maps = np.empty(self._maps_shape, dtype=np.uint8)
        world.observe_maps(maps)
        lidar = self.config.lidar
        depths = np.empty(lidar.observed_beams, dtype=np.float32)
        kernels.normalized_depths(
            world.depths, lidar.beams // lidar.observed_beams, lidar.max_range, depths
        )
        if lidar.noise_std > 0.0:
            noise = self.np_random.normal(0.0, lidar.noise_std / lidar.max_range, depths.shape)
            np.clip(depths + noise, 0.0, 1.0, out=depths, casting="unsafe")
        observed = {"maps": maps, "lidar": depths}
        clock = self.config.observation.stall_clock
        if clock is not None:
            stalled_for = world.sim_time - self._last_progress_time
            observed[STALL_CLOCK] = np.array([min(stalled_for / clock, 1.0)], dtype=np.float32)
        return observed

    def _info(self, collided: bool, new_area: float, rewards: dict[str, float]) -> dict[str, Any]:
        world = self.world
        return {
            "coverage": world.coverage,
            "new_area": new_area,
            "coverage_rate": new_area / self.config.episode.dt,
            **rewards,
            "path_length": world.path_length,
            "collisions": world.collisions,
            "sim_time": world.sim_time,
            "collided": collided,
            "pose": (float(world.pose[0]), float(world.pose[1]), float(world.pose[2])),
        }


def fixed_map(config: EnvConfig) -> GroundTruthMap | None:
    """The map every episode of ``config`` shares (``None``: a new one per reset), loaded once.

    Loading, resampling and what the map determines (:func:`lirl.world.state.map_facts`)
    are kept per process for the last few maps: an evaluation builds an environment per
    episode, and a vector environment one per copy, on the same map.
    """
    if config.map_path is not None:
        assert config.meters_per_pixel is not None
        path = Path(config.map_path)
        if not path.is_file():  # let the loader name the missing file
            return load_map(path, config.meters_per_pixel, config.cell_size, config.max_map_cells)
        stat = path.resolve().stat()
        return _cached_file_map(
            str(path.resolve()),
            stat.st_mtime_ns,
            stat.st_size,
            config.meters_per_pixel,
            config.cell_size,
            config.max_map_cells,
        )
    if config.map_seed is not None:
        return _cached_scenario_map(
            config.scenario,
            config.map_seed,
            config.cell_size,
            config.max_map_cells,
            config.map_size,
        )
    return None


@functools.lru_cache(maxsize=4)
def _cached_file_map(
    path: str, mtime_ns: int, size: int, meters_per_pixel: float, cell: float, max_cells: int
) -> GroundTruthMap:
    # mtime and size are in the key so that a rewritten file is read again.
    return load_map(path, meters_per_pixel, cell, max_cells)


@functools.lru_cache(maxsize=4)
def _cached_scenario_map(
    name: str, seed: int, cell: float, max_cells: int, size: float | None
) -> GroundTruthMap:
    return scenarios.generate(name, seed, cell, max_cells, size)


def time_cap(config: EnvConfig, truth_map: GroundTruthMap) -> float:
    """Simulated seconds an episode on ``truth_map`` may last.

    ``episode.max_time``, or for ``None`` a cap that scales with the reachable area of the
    map's largest drivable region, where random starts lie (:meth:`EnvConfig.scaled_time_cap`).
    """
    if config.episode.max_time is not None:
        return config.episode.max_time
    return config.scaled_time_cap(map_facts(truth_map, config).largest_reachable_area)


def with_time_cap(config: EnvConfig, truth_map: GroundTruthMap | None) -> EnvConfig:
    """``config`` with ``episode.max_time`` resolved for a fixed map (left as is without one)."""
    if truth_map is None:
        return config
    episode = dataclasses.replace(config.episode, max_time=time_cap(config, truth_map))
    return dataclasses.replace(config, episode=episode)


def effective_config(config: EnvConfig) -> EnvConfig:
    """The config an environment of ``config`` runs with: what results should record."""
    if config.episode.max_time is not None:
        return config
    return with_time_cap(config, fixed_map(config))
