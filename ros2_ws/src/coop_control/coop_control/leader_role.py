"""The leader (paper Fig. 2): it knows the task and walks it; stiff hands. No ROS.

The task is a desired object twist ``task(t_s) -> (vx, vy, yaw_rate)`` in the object's own frame; the
leader integrates it into its belief of the object pose and carries its stance centre rigidly with it
(:func:`~coop_control.leader_planner.rigid_point_velocity`), slowed down as a whole where its feet could
not follow. With a lift profile it also raises the object (:mod:`coop_control.lift`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from coop_control.admittance import LEADER_ADMITTANCE, AdmittanceParams
from coop_control.carrier_role import CarrierRole
from coop_control.footstep import FootstepPlan
from coop_control.leader_planner import (
    LeaderFootstepPlanner,
    LeaderPlannerParams,
    feasible_twist_scale,
    rigid_point_velocity,
)
from coop_control.lift import LiftController
from coop_control.local_frame import LocalFrame
from coop_control.obstacles import Obstacle
from coop_control.robot_model import RobotModel
from coop_control.rotations import rotation_2d
from coop_control.sensors import SensorData


class LeaderRole(CarrierRole):
    """Footsteps from the task (module doc); ``lift(t_s) -> height offset (m)`` of the object (a scenario's
    ``lift_profile``) raises the rest positions of both hands."""

    def __init__(self, robot: RobotModel, task: Callable[[float], Sequence[float]],
                 stance_in_object_xy: np.ndarray, admittance: AdmittanceParams = LEADER_ADMITTANCE,
                 planner: LeaderPlannerParams | None = None, lift: Callable[[float], float] | None = None,
                 obstacles: Sequence[Obstacle] = (), **kwargs):
        super().__init__(robot, admittance, **kwargs)
        self.task = task
        self.lift = LiftController(lift)
        self._nominal_hand_force_z = float(self.nominal_hand_force_world[0, 2])
        self.planner = LeaderFootstepPlanner(planner or LeaderPlannerParams(), self.gait, obstacles)
        self.stance_in_object_xy = np.asarray(stance_in_object_xy, dtype=float)
        self._object_pose = np.zeros(3)       # integrated from the task: the leader's own belief
        self._last_t: float | None = None

    def hand_forces_world(self, sensors: SensorData) -> np.ndarray:
        """As the carrier's; with a lift, first moves the hands' rest positions to this tick's offset and sets
        the load the WBC expects (every tick reads its sensors here, before the admittance step)."""
        if self.lift.profile is not None:
            offset_m = self.lift.offset_at(float(sensors.t_s))
            for k, hand in enumerate(self.hands):
                hand.set_reference(self.r_ref_local[k] + np.array([0.0, 0.0, offset_m]))
            measured = self.measured_hands_local        # last tick's, in F above the ground
            if measured is not None:
                extra = self.lift.extra_load_n(np.array([hand.r[2] for hand in self.hands]), measured[:, 2])
                rest = self.measured_load_n if self.measured_load_n is not None else self._nominal_hand_force_z
                self.nominal_hand_force_world[:, 2] = rest - extra
        return super().hand_forces_world(sensors)

    def _stance_centre_xy(self) -> np.ndarray:
        """Where the leader's stance centre belongs: carried rigidly with its belief of the object pose."""
        x, y, yaw = self._object_pose
        return np.array([x, y]) + rotation_2d(yaw) @ self.stance_in_object_xy

    def plan_footsteps(self, t_s: float, frame: LocalFrame) -> tuple[FootstepPlan | None, float]:
        t0 = time.perf_counter()
        twist = np.asarray(self.task(t_s), dtype=float)
        # a task faster than the feet can follow is slowed down as a whole: the object keeps the commanded path
        wanted = rigid_point_velocity(self._object_pose[:2], self._object_pose[2], twist, self._stance_centre_xy())
        twist = feasible_twist_scale(wanted, frame.yaw, self.gait, self.planner.params) * twist
        if self._last_t is not None:
            dt = t_s - self._last_t
            x, y, yaw = self._object_pose
            c, s = math.cos(yaw), math.sin(yaw)
            self._object_pose = np.array([x + (c * twist[0] - s * twist[1]) * dt,
                                          y + (s * twist[0] + c * twist[1]) * dt, yaw + twist[2] * dt])
        self._last_t = t_s
        velocity = rigid_point_velocity(self._object_pose[:2], self._object_pose[2], twist, self._stance_centre_xy())
        plan = self.planner.plan(t_s, self.agent.plan, velocity)
        return plan, 1e3 * (time.perf_counter() - t0)
