"""The follower (paper Fig. 2, Sect. V): it knows nothing but its own hands; compliant hands. No ROS.

Its reactive footstep planner (:mod:`coop_control.follower_planner`) turns the admittance
displacement of its hands into footsteps. While its way is blocked (:meth:`FollowerRole.block`: an obstacle only
it knows of, its feet held; the ``follower_blocked`` fault) its footsteps are frozen: the step in the air lands where
it was planned, then it steps in place, its planner paused (restarted afresh when the way is free); its hands stay
compliant.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE, AdmittanceParams
from coop_control.carrier_role import CarrierRole
from coop_control.constants import CONTROL_PERIOD_S
from coop_control.follower_planner import FollowerFootstepPlanner, FollowerPlannerParams, extend_in_place
from coop_control.footstep import FootstepPlan, shift_plan
from coop_control.local_frame import LocalFrame
from coop_control.obstacles import Obstacle
from coop_control.robot_model import RobotModel
from coop_control.step_limits import fixed_prefix

BLOCK_KIND = 'follower_blocked'     # the fault blocking a follower's way; its event's text: "<kind> <agent> <until_s>"


def parse_block(text: str) -> tuple[str, float] | None:
    """``(agent, until_s)`` of a ``follower_blocked`` event's text, else None."""
    parts = text.split()
    if len(parts) != 3 or parts[0] != BLOCK_KIND:
        return None
    return parts[1], float(parts[2])


class FollowerRole(CarrierRole):
    """Reactive footsteps from the admittance displacement (Sect. V)."""

    def __init__(self, robot: RobotModel, admittance: AdmittanceParams = FOLLOWER_ADMITTANCE,
                 planner: FollowerPlannerParams | None = None, obstacles: Sequence[Obstacle] = (), **kwargs):
        super().__init__(robot, admittance, **kwargs)
        self.planner = FollowerFootstepPlanner(planner or FollowerPlannerParams(), self.gait, obstacles)
        self.blocked_s: tuple[float, float] | None = None    # [from, until) sim time its way is blocked
        self._was_blocked = False

    def block(self, from_s: float, until_s: float) -> None:
        """Its way is blocked over ``[from_s, until_s)`` (sim time): it steps in place then."""
        self.blocked_s = (float(from_s), float(until_s))

    def blocked(self, t_s: float) -> bool:
        return self.blocked_s is not None and self.blocked_s[0] <= t_s + 1e-9 < self.blocked_s[1]

    def plan_footsteps(self, t_s: float, frame: LocalFrame) -> tuple[FootstepPlan | None, float]:
        p = self.planner
        if self.blocked(t_s):      # its footsteps frozen: the step in the air lands, then it steps in place
            self._was_blocked = True
            shifted = shift_plan(self.agent.plan, t_s)
            keep = fixed_prefix(shifted, t_s, self.gait.double_support_s, p.params.limits.freeze_swing_fraction)
            return extend_in_place(FootstepPlan(shifted.steps[:keep], shifted.previous), self.gait.planned_steps), 0.0
        if self._was_blocked:      # the planner starts afresh from the hands as they are now
            self._was_blocked = False
            p.pid.reset()
        plan = p.update(t_s, self.agent.plan, self.hands[0].r, self.hands[1].r, self.r_ref_local[0],
                        self.r_ref_local[1], frame, CONTROL_PERIOD_S)
        return plan, p.last_solve_ms

    def report(self) -> tuple[np.ndarray, float, np.ndarray]:
        p = self.planner
        return p.delta_p.copy(), float(p.delta_theta), p.hand_error.copy()
