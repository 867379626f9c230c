"""Where a planner's time to 95 % goes: turning in place, revisits, the wall band (issue 9 §4).

    python benchmarks/time_budget.py --agent spiral-stc --scenario office
    python benchmarks/time_budget.py --agent ba-star --map ../shared/maps/rl-cpp/train_1_4.png \
        --meters-per-pixel 0.0375 [--preset rl-cpp] [--seed 0]

runs one episode and splits t95 into the ideal bound 0.95·A ÷ (swath·v_max) and what it
adds, step by step up to t95:

* **turning**: steps that turn in place (commanded speed under 5 % of v_max);
* **revisits**: steps that drive but paint under 10 % of a full swath's new area, i.e.
  over floor already covered (transits, backtracking, doubled passes);
* **partial swath**: the time the painting steps took beyond what their new area needs
  at a full swath and v_max (a swath half over a wall or over the previous pass, slowing
  for curves and stops).

Each part is split by where the robot's centre was: in the **wall band** (within one tool
radius of the clearance limit, i.e. closer than radius + collision margin + r_c to an
obstacle: the poses of the pass along a wall) or on the **open floor**.  The parts and the
bound add up to t95 (the first step's coverage aside).  The band uses the ground truth
obstacles: this is scoring, not what the planner may know.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy import ndimage

from lirl.runs.agent_lookup import make_controller
from lirl.runs.policy_controller import as_observed_by
from lirl.world.env import CoverageEnv
from lirl.world.overrides import build_env_config

TURN_SHARE = 0.05  # commanded speed below this share of v_max: a turn in place
REVISIT_SHARE = 0.1  # new area below this share of a full swath's step: a revisit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agent", required=True)
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--scenario")
    where.add_argument("--map")
    parser.add_argument("--meters-per-pixel", type=float)
    parser.add_argument("--preset")
    parser.add_argument("--coverage")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = build_env_config(
        scenario=args.scenario,
        map_path=args.map,
        meters_per_pixel=args.meters_per_pixel,
        preset=args.preset,
        coverage=args.coverage,
    )
    controller = make_controller(args.agent, seed=args.seed)
    env = CoverageEnv(as_observed_by(config, getattr(controller, "stall_clock", None)))
    obs, info = env.reset(seed=args.seed)
    controller.reset(env)
    world = env.world
    area, swath = world.reachable_area, world.swath_width
    v_max, dt = config.robot.max_linear_speed, config.episode.dt
    full_step = swath * v_max * dt  # m² one step paints at best
    # Distance from each cell to the nearest obstacle (the map's edge counts as one).
    padded = np.pad(world.truth.astype(bool), 1, constant_values=True)
    clearance = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * world.cell_size
    band_edge = config.robot.radius + world.collision_margin + config.robot.tool_radius
    kinds = ("turning", "revisits", "partial swath")
    parts = {(kind, zone): 0.0 for kind in kinds for zone in ("band", "open")}
    band_time = 0.0
    steps, coverage = 0, float(info["coverage"])
    while coverage < 0.95:
        r, c = world.cell_of(float(world.pose[0]), float(world.pose[1]))
        zone = "band" if clearance[r, c] < band_edge else "open"
        action = controller.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        new = (float(info["coverage"]) - coverage) * area
        coverage = float(info["coverage"])
        band_time += dt if zone == "band" else 0.0
        if abs(float(action[0])) < TURN_SHARE:
            parts["turning", zone] += dt
        elif new < REVISIT_SHARE * full_step:
            parts["revisits", zone] += dt
        else:  # painting: the time beyond what its new area needs at a full swath
            parts["partial swath", zone] += dt - new / (swath * v_max)
        if terminated or truncated or getattr(controller, "done", False):
            break
    if coverage < 0.95:
        print(f"did not reach 95 % ({100 * coverage:.1f} % after {steps} steps)")
        return
    t95 = steps * dt
    bound = 0.95 * area / (swath * v_max)
    # The band's floor: what a centre in the band paints (one tool radius further).
    band_floor = world.reachable.astype(bool) & (clearance < band_edge + config.robot.tool_radius)
    print(
        f"{args.agent} on {args.scenario or args.map}: t95 {t95 / 60:.1f} min, "
        f"bound {bound / 60:.1f} min, t95 / bound {t95 / bound:.2f}; the wall band holds "
        f"{100 * band_floor.sum() * world.cell_size**2 / area:.0f} % of the reachable area "
        f"and took {100 * band_time / t95:.0f} % of t95"
    )
    print(f"  {'added to the bound (× bound)':30s} {'wall band':>10s} {'open floor':>10s}")
    for kind in kinds:
        band, open_ = parts[kind, "band"] / bound, parts[kind, "open"] / bound
        print(f"  {kind:30s} {band:10.2f} {open_:10.2f}")
    rest = (t95 - bound - sum(parts.values())) / bound
    print(f"  {'rest (the first step)':30s} {rest:10.2f}")


if __name__ == "__main__":
    main()
