"""Drive the robot to a planner's goals: the composition every grid planner shares.

A coverage planner here is only a *goal source*: given what is known, it
names the next point to visit (a cell centre for Spiral-STC and BA*, a
frontier for frontier exploration).  :class:`GoalDriver` owns everything else
— the inflated known map, a collision-free route to the goal (a straight
line when it is clear, else A*), the path follower, and replanning when the
lidar reveals an obstacle on the way — so each planner module holds only what
makes it different.

No goal is driven at forever (issue 9, §2): a goal is given up — the source
marks it unreachable and offers the next — after ``max_goal_bumps``
collisions on the way to it, or when the robot has not advanced along its
route for ``max_no_progress_steps`` steps (turning in place, shuttling between
routes that each replan flips, or the follower's detour back to a segment's
start when a corner the route grazes stops it).  Each collision blocks the
spot in the known map (:meth:`lirl.planners.known_map.KnownMap.mark_bump`),
and so does a goal given up for no progress, at the farthest point reached
along the route, facing the way on: without that, the next goal's route ran
into the same spot (rl-cpp ``train_3_6``: BA* gave up 25 goals in a row there
and stalled at 61 %).  A source with nothing reachable left sets ``done``,
which ends the episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from lirl.planners.follower import FollowerConfig, PathFollower
from lirl.planners.known_map import KnownMap


class GoalSource(Protocol):
    """What a grid planner provides to :class:`GoalDriver`."""

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None: ...

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        """The next point to drive to, or None when the planner has nothing left."""
        ...

    def unreachable(self, goal: tuple[float, float]) -> None:
        """The driver found no route to ``goal``; do not offer it again."""
        ...

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        """True if driving on to ``goal`` is no longer useful (checked every step)."""
        ...


@dataclass(frozen=True)
class DriverConfig:
    """How goals are driven to; distances in metres."""

    follower: FollowerConfig = FollowerConfig()
    clearance_slack_m: float = 0.0
    max_goal_tries: int = 50
    max_steps_per_goal: int = 2000
    # Steps without advancing along the route before a goal is given up.  A turn in place
    # takes at most π / (ω_max·Δt) steps (4 at ω_max 2 rad/s, Δt 0.5 s); longer means a
    # livelock (outdoor: thin obstacles that the lidar marks and clears by turns flip the
    # route, so the robot turns back and forth; an unseen map edge: the robot backs off and
    # drives in again).  A slower-turning robot gets at least two half-turns and four steps
    # (:meth:`no_progress_bound`).
    max_no_progress_steps: int = 12
    # Collisions on the way to one goal before it is given up.  Three: the first two may be
    # tracking error against a known wall (the back-off and the bump memory clear them).
    max_goal_bumps: int = 3

    def __post_init__(self) -> None:
        if self.clearance_slack_m < 0:
            raise ValueError("clearance_slack_m must be non-negative")
        bounds = (
            self.max_goal_tries,
            self.max_steps_per_goal,
            self.max_no_progress_steps,
            self.max_goal_bumps,
        )
        if min(bounds) < 1:
            raise ValueError(
                "max_goal_tries, max_steps_per_goal, max_no_progress_steps and max_goal_bumps "
                f"must be positive, got {bounds}"
            )

    def no_progress_bound(self, max_angular_speed: float, dt: float) -> int:
        """Steps without progress allowed for a robot turning at ``max_angular_speed``.

        A detour turns in place twice (away to the segment's start and back, up to π
        each) before the route shortens again.  At the rl-cpp robot's 1 rad/s that alone
        is 14 steps: a fixed 12 gave up goals in open space and the no-progress marks of
        those give-ups walled the robot in (rl-cpp ``train_5_1``, Spiral-STC: 28.5 %).
        """
        half_turn = math.ceil(math.pi / (max_angular_speed * dt))
        return max(self.max_no_progress_steps, 2 * half_turn + 4)


class GoalDriver:
    """A :class:`lirl.planners.registry.Controller` built from a goal source."""

    def __init__(self, source: GoalSource, config: DriverConfig | None = None) -> None:
        self.source = source
        self.config = config or DriverConfig()
        self.known: KnownMap | None = None
        self.follower: PathFollower | None = None
        self.goal: tuple[float, float] | None = None
        self.done = False
        self._bumps = 0
        self._blocked_replans = 0
        self._last_forward = 0.0
        self._no_progress_bound = self.config.max_no_progress_steps
        self._reset_goal_watch()
        self.given_up = 0  # goals abandoned after they were set (no route, bounds)

    def _reset_goal_watch(self) -> None:
        """Fresh progress bounds for a new goal (the first step sets the best route length)."""
        self._goal_steps = 0
        self._goal_bumps = 0
        self._best_left = math.inf
        self._no_progress = 0
        self._farthest: tuple[float, float, float] | None = None  # pose facing the route on

    def reset(self, env: Any) -> None:
        world = env.world
        cfg = world.config
        clearance = cfg.robot.radius + world.collision_margin + self.config.clearance_slack_m
        self.known = KnownMap(world, clearance, sense_range_m=cfg.lidar.max_range)
        self.follower = PathFollower(
            self.config.follower,
            max_linear_speed=cfg.robot.max_linear_speed,
            max_angular_speed=cfg.robot.max_angular_speed,
            dt=cfg.episode.dt,
        )
        known = self.known
        self._no_progress_bound = self.config.no_progress_bound(
            cfg.robot.max_angular_speed, cfg.episode.dt
        )
        self.follower.is_safe = known.segment_clear
        # The world checks the end of every sub-step of at most half a cell; checking the
        # arc as coarser chords let a pose a hair from a cell edge turn into it (warehouse).
        self.follower.check_spacing = 0.5 * known.cell
        pose = self._pose()
        self.source.reset(self.known, pose)
        self.goal = None
        self.done = False
        self.given_up = 0
        self._bumps = self._blocked_replans = 0
        self._last_forward = 0.0
        self._reset_goal_watch()

    def _pose(self) -> tuple[float, float, float]:
        assert self.known is not None
        p = self.known.world.pose
        return float(p[0]), float(p[1]), float(p[2])

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        action = self._act(info)
        self._last_forward = float(action[0])
        return action

    def _act(self, info: dict[str, Any]) -> np.ndarray:
        assert self.known is not None and self.follower is not None
        pose = self._pose()
        changed = self.known.update(pose[0], pose[1])
        collided = bool(info.get("collided", False))
        if collided and self._last_forward != 0.0:
            self.known.mark_bump(pose, math.copysign(1.0, self._last_forward))
            self._goal_bumps += 1
        self._bumps = self._bumps + 1 if collided else 0
        if self.goal is not None and self._goal_bumps >= self.config.max_goal_bumps:
            self._give_up()
        if self._bumps >= 3:
            # Pinned against something the map does not show: back off, then replan.
            self._bumps = 0
            if self.goal is not None:
                self._route_to(self.goal, pose)
            back = -0.5 * self.follower.v_max * self.follower.dt
            behind = (pose[0] + back * math.cos(pose[2]), pose[1] + back * math.sin(pose[2]))
            if self.known.segment_clear((pose[0], pose[1]), behind):
                return np.array([-0.5, 0.0], dtype=np.float32)
            return np.array([0.0, 1.0], dtype=np.float32)  # no room behind: turn in place
        if not self.follower.blocked:
            self._blocked_replans = 0
        if self.goal is not None:
            self._watch_progress(pose)
            if (
                self._goal_steps > self.config.max_steps_per_goal
                or self._no_progress > self._no_progress_bound
            ):
                if self._farthest is not None:
                    self.known.mark_bump(self._farthest, 1.0)  # where the route could not go on
                self._give_up()
            elif self.source.goal_obsolete(self.goal):
                self._drop_goal()
            elif self.follower.blocked or collided or (changed and not self._route_clear()):
                # A route the follower keeps refusing without moving would stall the episode.
                self._blocked_replans += int(self.follower.blocked)
                if self._blocked_replans > 5 and self.known.forget_bumps():
                    # What it refuses may be the marks beside the robot: the route from the
                    # cell's centre clears them, the chord from the pose does not, and every
                    # next goal was given up in turn (BA*, train_5_16: stalled at 48.8 %).
                    self._blocked_replans = 0
                if self._blocked_replans > 5 or not self._route_to(self.goal, pose):
                    self._blocked_replans = 0
                    self._give_up()
        if self.goal is not None and self._nearly_there(pose):
            self._chain_next_goal()
        if self.follower.done:
            self.goal = None
            self._next_goal(pose)
        if self.goal is None:
            return np.zeros(2, dtype=np.float32)
        action = self.follower.action(pose)
        if self.follower.done:  # arrived this very step: do not waste it standing still
            self.goal = None
            self._next_goal(pose)
            if self.goal is not None:
                action = self.follower.action(pose)
        return action

    def _watch_progress(self, pose: tuple[float, float, float]) -> None:
        """Count steps in which the robot did not shorten the route still ahead of it.

        A replan or a chained goal resets the best length (to the new route's)
        but not the count: driving the new route shortens it at once, while
        shuttling between routes that never get driven does not.
        """
        assert self.follower is not None
        self._goal_steps += 1
        left = self._route_left(pose)
        if left < self._best_left - 1e-3:
            self._best_left = left
            self._no_progress = 0
            ahead = self.follower.remaining()
            dx, dy = (ahead[0, 0] - pose[0], ahead[0, 1] - pose[1]) if ahead.size else (0.0, 0.0)
            on = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-6 else pose[2]
            self._farthest = (pose[0], pose[1], on)
        else:
            self._no_progress += 1

    def _route_left(self, pose: tuple[float, float, float]) -> float:
        """Length (m) of the route from the pose through the vertices still ahead."""
        assert self.follower is not None
        ahead = np.vstack([[pose[0], pose[1]], self.follower.remaining()])
        return float(np.sum(np.hypot(*np.diff(ahead, axis=0).T)))

    def _give_up(self) -> None:
        """No route, or no progress within the bounds: the source marks the goal unreachable."""
        assert self.goal is not None
        self.given_up += 1
        self.source.unreachable(self.goal)
        self._drop_goal()

    def _nearly_there(self, pose: tuple[float, float, float]) -> bool:
        """The goal is within one step's drive: time to line up the next one behind it."""
        assert self.follower is not None and self.goal is not None and self.known is not None
        reach = self.follower.v_max * self.follower.dt + self.follower.lookahead
        left = self.follower.remaining()
        return (
            left.shape[0] <= 1
            and math.hypot(self.goal[0] - pose[0], self.goal[1] - pose[1]) <= reach
        )

    def _chain_next_goal(self) -> None:
        """Append the route to the next goal so straight passes are driven without stopping."""
        assert self.follower is not None and self.goal is not None and self.known is not None
        for _ in range(self.config.max_goal_tries):
            nxt = self.source.next_goal((self.goal[0], self.goal[1], 0.0))
            if nxt is None:
                return  # asked again from the robot's pose once this goal is reached
            path = self.known.plan(self.goal, nxt)
            if path is not None:
                self.follower.extend(path)
                self.goal = nxt
                self._reset_goal_watch()
                return
            self.source.unreachable(nxt)

    def _drop_goal(self) -> None:
        assert self.follower is not None
        self.goal = None
        self.follower.set_path(np.zeros((0, 2)))

    def _next_goal(self, pose: tuple[float, float, float]) -> None:
        assert self.known is not None
        for _ in range(self.config.max_goal_tries):
            goal = self.source.next_goal(pose)
            if goal is None:
                # The source's own search runs over the marked map too: marks around the
                # robot sealed it into 18 cells (rl-cpp train_5_1, Spiral-STC: done at 28 %).
                if self.known.forget_bumps():
                    continue
                self.done = True
                return
            if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) < 1e-6:
                continue  # already there
            if self._route_to(goal, pose):
                self.goal = goal
                self._reset_goal_watch()
                return
            self.source.unreachable(goal)

    def _route_to(self, goal: tuple[float, float], pose: tuple[float, float, float]) -> bool:
        assert self.known is not None and self.follower is not None
        path = self.known.plan((pose[0], pose[1]), goal)
        if path is None:
            return False
        self.follower.set_path(np.vstack([[pose[0], pose[1]], path]))
        self._best_left = self._route_left(pose)  # the new route's; the no-progress count goes on
        return True

    def _route_clear(self) -> bool:
        """The next two segments of the route are still clear of known obstacles."""
        assert self.known is not None and self.follower is not None
        ahead = self.follower.remaining()[:2]
        # From the current segment's start, not the pose: tracking error may
        # leave the centre a hair inside the inflation without any danger.
        start = self.follower.path[self.follower.segment]
        a = (float(start[0]), float(start[1]))
        for b in ahead:
            if not self.known.segment_clear(a, (float(b[0]), float(b[1]))):
                return False
            a = (float(b[0]), float(b[1]))
        return True
