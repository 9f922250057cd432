"""IS-MPC footstep adaptation on a G1 walking alone (real world, agent, solvers): a footstep the IS-MPC moved is where
the foot lands, although the leader's planner replans that step from its velocity command on every tick."""

from __future__ import annotations

from coop_control.footstep import GaitParams
from coop_control.ismpc import MpcParams
from coop_control.robot_model import load_robot
from coop_control.step_limits import StepLimits
from coop_sim import walk_bench

ADAPTATION = MpcParams(footstep_adaptation_m=(0.1, 0.15), footstep_adaptation_inward_m=0.05,
                       footstep_region_m=(0.4, 0.3))
PUSH = walk_bench.Push(1.5, 2.0, (0.0, -10.0, 0.0))     # 10 N towards -y held on the torso from 1.5 s


def _lateral_offsets(landings) -> list[tuple[float, float, float]]:
    """(|y offset from the support before|, planned y, measured y) of every landing after the first."""
    return [(abs(b.planned.y - a.planned.y), b.planned.y, float(b.measured_xy[1]))
            for a, b in zip(landings[:-1], landings[1:], strict=True)]


def test_a_footstep_the_mpc_moved_is_where_the_foot_lands():
    width = GaitParams(step_width_m=load_robot().foot_separation_m).step_width_m
    planner_half_y = 0.5 * StepLimits().step_region_m[1]     # how far the leader's planner moves a step sideways
    fixed = walk_bench.run('forward', progress=False, push=PUSH, duration_scale=0.5)
    moved = walk_bench.run('forward', progress=False, push=PUSH, duration_scale=0.5, mpc_params=ADAPTATION)
    # without adaptation every step is the planner's, within its region about the nominal width
    assert all(off <= width + planner_half_y + 1e-6 for off, _, _ in _lateral_offsets(fixed['landings']))
    # with it, the right foot after the push lands outwards, beyond the planner's region, where the IS-MPC put it
    beyond = [(off, planned, measured) for off, planned, measured in _lateral_offsets(moved['landings'])
              if off > width + planner_half_y + 0.05]
    assert beyond, _lateral_offsets(moved['landings'])
    for _, planned, measured in beyond:
        assert abs(measured - planned) < 0.01
    # and the walk lasts longer under the same push
    assert moved['sim_time_s'] > fixed['sim_time_s'] + 0.5
