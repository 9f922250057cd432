"""IS-MPC test fixtures: the HRP-4 LIP carrying half of a 10 kg table, scripted walks and their F-step plans."""

from __future__ import annotations

import math

import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, scripted_walk
from coop_control.ismpc import IsMpc, MpcParams, MpcState, moving_box
from coop_control.lip import ExtendedLip, pendulum_frequency

GAIT = GaitParams()
ETA = pendulum_frequency(38.0, 0.75, -49.05)     # HRP-4 carrying half of a 10 kg table
DELTA = 0.01
HALF_BOX = 0.035


def walking_steps(speed_mps: float = 0.1, duration_s: float = 10.0, yaw_rate_radps: float = 0.0,
                  stand_s: float = 1.0) -> tuple[list[Footstep], Footstep]:
    """A forward walk (``scripted_walk``) and the support before its first step."""
    steps = scripted_walk(GAIT, duration_s, speed_mps, yaw_rate_radps, stand_s)
    return steps, Footstep(0.0, 0.0, 0.0, Foot.LEFT, -GAIT.step_duration_s, GAIT.step_duration_s)


def plan_at(steps: list[Footstep], previous0: Footstep, t_s: float) -> FootstepPlan:
    """The F-step plan seen at ``t_s`` (the timeline convention of footstep.py)."""
    j = 0
    while j + 1 < len(steps) and t_s >= steps[j + 1].t_start_s:
        j += 1
    return FootstepPlan(tuple(steps[j:j + GAIT.planned_steps + 1]), previous0 if j == 0 else steps[j - 1])


def box_error(plan: FootstepPlan, t_s: float, zmp: np.ndarray) -> np.ndarray:
    centre, yaw = moving_box(plan, t_s, 1, DELTA, GAIT.double_support_s)
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    return np.array([[c, s], [-s, c]]) @ (zmp - centre[0])


def walked_state(steps: list[Footstep], prev0: Footstep, t_end_s: float, mpc: IsMpc | None = None) -> MpcState:
    """The LIP state after walking the plan without disturbance until ``t_end_s`` (a feasible state), planned by
    ``mpc`` (None: the HRP-4's of these fixtures) and integrated with its eta."""
    mpc = mpc or IsMpc(MpcParams(yaw_tolerance_rad=1.0), GAIT, ETA)
    plant = ExtendedLip(mpc.eta_now, DELTA)
    s = np.zeros((3, 2))
    for k in range(int(round(t_end_s / DELTA))):
        res = mpc.step(k * DELTA, MpcState(s[0], s[1], s[2]), plan_at(steps, prev0, k * DELTA), np.zeros(2))
        assert res.ok
        s = plant.step(s, res.zmp_velocity, np.zeros(2))
    return MpcState(s[0], s[1], s[2])


W_TRUE = np.array([0.3, -0.2])    # m/s^2; w / eta^2 = 2 cm / 1.4 cm of CoM offset
