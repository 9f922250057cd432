"""The leader (paper Fig. 2): it knows the task and walks it; stiff hands. No ROS.

The task is a desired object twist ``task(t_s) -> (vx, vy, yaw_rate)`` in the object's own frame; the
leader integrates it into its belief of the object pose and carries its stance centre rigidly with it
(:func:`~coop_control.leader_planner.rigid_point_velocity`), slowed down as a whole where its feet could
not follow. With a lift profile it also raises the object (:mod:`coop_control.lift`).

Beyond the paper, the leader paces its task by what it feels of the follower (:mod:`coop_control.follower_feel`):
the task runs on its own time tau, ``dtau/dt = s``, with s the pace the drag on its hands allows; s = 1 (the
paper's leader) keeps tau = t exactly. The object keeps the task's path, later.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from coop_control.admittance import LEADER_ADMITTANCE, AdmittanceParams
from coop_control.carrier_role import CarrierRole
from coop_control.constants import GRAVITY_MPS2
from coop_control.follower_feel import FollowerFeel, FollowerFeelParams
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
from coop_control.sensors import SensorData


class LeaderRole(CarrierRole):
    """Footsteps from the task (module doc); ``lift(t_s) -> height offset (m)`` of the object (a scenario's
    ``lift_profile``) raises the rest positions of both hands; ``feel`` paces both by the follower (module doc)."""

    def __init__(self, robot: RobotModel, task: Callable[[float], Sequence[float]],
                 stance_in_object_xy: np.ndarray, admittance: AdmittanceParams = LEADER_ADMITTANCE,
                 planner: LeaderPlannerParams | None = None, lift: Callable[[float], float] | None = None,
                 obstacles: Sequence[Obstacle] = (), feel: FollowerFeelParams | None = None, **kwargs):
        super().__init__(robot, admittance, **kwargs)
        self.task = task
        self.feel = FollowerFeel(feel)
        self.task_lag_s = 0.0                 # t - tau: how far the paced task is behind the clock
        self.lift = LiftController(lift)
        self._nominal_hand_force_z = float(self.nominal_hand_force_world[0, 2])
        self.planner = LeaderFootstepPlanner(planner or LeaderPlannerParams(), self.gait, obstacles)
        self.stance_in_object_xy = np.asarray(stance_in_object_xy, dtype=float)
        self._object_pose = np.zeros(3)       # integrated from the task: the leader's own belief
        self._last_t: float | None = None
        self._lift_t_s = 0.0                  # the time of the last sensor reading (the lift's now)
        if lift is None:
            self.vertical_force_change = None   # nothing known of the load's change

    def hand_forces_world(self, sensors: SensorData) -> np.ndarray:
        """As the carrier's; with a lift, first moves the hands' rest positions to this tick's offset and sets
        the load the WBC expects (every tick reads its sensors here, before the admittance step)."""
        self._lift_t_s = float(sensors.t_s)
        if self.lift.profile is not None:
            offset_m = self.lift.offset_at(self.task_time_s(float(sensors.t_s)))
            for k, hand in enumerate(self.hands):
                hand.set_reference(self.r_ref_local[k] + np.array([0.0, 0.0, offset_m]))
            measured = self.measured_hands_local        # last tick's, in F above the ground
            if measured is not None:
                extra = self.lift.extra_load_n(np.array([hand.r[2] for hand in self.hands]), measured[:, 2])
                rest = self.measured_load_n if self.measured_load_n is not None else self._nominal_hand_force_z
                self.nominal_hand_force_world[:, 2] = rest - extra
        return super().hand_forces_world(sensors)

    def vertical_force_change(self, times_s: np.ndarray) -> np.ndarray:
        """The lift's known change of the vertical force on the hands (:meth:`LiftController.inertial_force_change_n`
        for the weighed share, or the nominal one before weighing); zero without a lift."""
        rest = self.measured_load_n.sum() if self.measured_load_n is not None else 2.0 * self._nominal_hand_force_z
        # the lift runs on the paced task's time: the lag of now carried over the horizon
        return self.lift.inertial_force_change_n(self.task_time_s(self._lift_t_s), self.task_time_s(times_s),
                                                 -float(rest) / GRAVITY_MPS2)

    def task_time_s(self, t_s: float) -> float:
        """tau, the paced task's own time at clock time ``t_s``."""
        return t_s - self.task_lag_s

    def _stance_centre_xy(self) -> np.ndarray:
        """Where the leader's stance centre belongs: carried rigidly with its belief of the object pose."""
        x, y, yaw = self._object_pose.tolist()
        sx, sy = self.stance_in_object_xy.tolist()
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([x + (c * sx - s * sy), y + (s * sx + c * sy)])

    def plan_footsteps(self, t_s: float, frame: LocalFrame) -> tuple[FootstepPlan | None, float]:
        t0 = time.perf_counter()
        twist = np.asarray(self.task(self.task_time_s(t_s)), dtype=float)
        # a task faster than the feet can follow is slowed down as a whole: the object keeps the commanded path
        wanted = rigid_point_velocity(self._object_pose[:2], self._object_pose[2], twist, self._stance_centre_xy())
        forces = self.force_filter.value
        pace = self.feel.update(t_s, forces, self.nominal_hand_force_world, wanted[:2]) if forces is not None else 1.0
        twist = feasible_twist_scale(wanted, frame.yaw, self.gait, self.planner.params) * twist
        if pace < 1.0:
            twist = pace * twist
        if self._last_t is not None:
            dt = t_s - self._last_t
            if pace < 1.0:
                self.task_lag_s += (1.0 - pace) * dt
            x, y, yaw = self._object_pose
            c, s = math.cos(yaw), math.sin(yaw)
            self._object_pose = np.array([x + (c * twist[0] - s * twist[1]) * dt,
                                          y + (s * twist[0] + c * twist[1]) * dt, yaw + twist[2] * dt])
        self._last_t = t_s
        velocity = rigid_point_velocity(self._object_pose[:2], self._object_pose[2], twist, self._stance_centre_xy())
        plan = self.planner.plan(t_s, self.agent.plan, velocity)
        return plan, 1e3 * (time.perf_counter() - t0)
