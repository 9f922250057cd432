"""The follower (paper Fig. 2, Sect. V): it knows nothing but its own hands; compliant hands. No ROS.

Its reactive footstep planner (:mod:`coop_control.follower_planner`) turns the admittance
displacement of its hands into footsteps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE, AdmittanceParams
from coop_control.carrier_role import CarrierRole
from coop_control.constants import CONTROL_PERIOD_S
from coop_control.follower_planner import FollowerFootstepPlanner, FollowerPlannerParams
from coop_control.footstep import FootstepPlan
from coop_control.local_frame import LocalFrame
from coop_control.obstacles import Obstacle
from coop_control.robot_model import RobotModel


class FollowerRole(CarrierRole):
    """Reactive footsteps from the admittance displacement (Sect. V)."""

    def __init__(self, robot: RobotModel, admittance: AdmittanceParams = FOLLOWER_ADMITTANCE,
                 planner: FollowerPlannerParams | None = None, obstacles: Sequence[Obstacle] = (), **kwargs):
        super().__init__(robot, admittance, **kwargs)
        self.planner = FollowerFootstepPlanner(planner or FollowerPlannerParams(), self.gait, obstacles)

    def plan_footsteps(self, t_s: float, frame: LocalFrame) -> tuple[FootstepPlan | None, float]:
        p = self.planner
        plan = p.update(t_s, self.agent.plan, self.hands[0].r, self.hands[1].r, self.r_ref_local[0],
                        self.r_ref_local[1], frame, CONTROL_PERIOD_S)
        return plan, p.last_solve_ms

    def report(self) -> tuple[np.ndarray, float, np.ndarray]:
        p = self.planner
        return p.delta_p.copy(), float(p.delta_theta), p.hand_error.copy()
