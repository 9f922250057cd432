"""The cooperative world of a scenario: two humanoids facing each other across a carried object.

ROS-free. Built on :class:`coop_sim.world.World` (robots, servos, wrist F/T sensors) with the object
added to the same ``MjSpec``: a free body (table top or bar with handles) whose grasps are MuJoCo
weld equality constraints between each hand and the object, set to the relative pose of the
standing grasp at reset. Frames: at t = 0 the object frame is the world frame; its x axis points
from the follower (at -x, facing +x) to the leader (at +x, facing -x).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from coop_control.robot_model import RobotModel, load_robot
from coop_sim.scenario import Scenario
from coop_sim.world import Obstacle, RobotPlacement, World

AGENT_YAW_RAD = {'follower': 0.0, 'leader': math.pi}
AGENT_SIDE = {'follower': -1.0, 'leader': 1.0}


@dataclasses.dataclass(frozen=True)
class GraspStatus:
    kept: bool
    max_error_m: float


OBJECT_HALF_LENGTH_M = 0.5


def stance_distance_m(robot: RobotModel) -> float:
    """Distance from each robot's stance centre to the object centre at t = 0."""
    return OBJECT_HALF_LENGTH_M + float(robot.spec.hand_target_m[0])


def obstacles_from_scenario(scenario: Scenario) -> list[Obstacle]:
    out = []
    for o in scenario.obstacles:
        if o.kind == 'cylinder':
            out.append(Obstacle('cylinder', o.x, o.y, (o.radius_m, 0.5 * o.height_m), o.yaw_rad))
        else:
            out.append(Obstacle('box', o.x, o.y, tuple(0.5 * s for s in o.size_m), o.yaw_rad))
    return out


class CoopWorld(World):
    """Leader and follower robots, the scenario's object welded to their hands, and its obstacles."""

    OBJECT = 'object'

    def __init__(self, scenario: Scenario, robot: RobotModel | None = None, grasp_loss_error_m: float = 0.05):
        self.scenario = scenario
        self.robot_model = robot or load_robot('g1')
        self.grasp_loss_error_m = grasp_loss_error_m
        self.agents = ('leader', 'follower') if scenario.leader.kind == 'robot' else ('follower',)
        self.object_half_length_m = OBJECT_HALF_LENGTH_M
        self.stance_distance_m = stance_distance_m(self.robot_model)
        placements = [
            RobotPlacement(a, self.robot_model, AGENT_SIDE[a] * self.stance_distance_m, 0.0, AGENT_YAW_RAD[a])
            for a in self.agents
        ]
        self._rng = np.random.default_rng(scenario.seed)
        super().__init__(placements, obstacles_from_scenario(scenario))
        m = self.model
        self.object_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.OBJECT)
        joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, 'object_root')
        self._object_qpos = m.jnt_qposadr[joint]
        self._welds = []
        for a in self.agents:
            for side in ('left', 'right'):
                eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f'grasp_{a}_{side}')
                hand = self.robots[a].hand_bodies[0 if side == 'left' else 1]
                self._welds.append((a, side, eq, hand))
        self.grasp_lost = False
        self.reset()

    def _build_spec(self, robots, obstacles, timestep_s):  # noqa: D401 - extends World's spec
        spec = World._build_spec(robots, obstacles, timestep_s)
        scenario = self.scenario
        height = float(self.robot_model.spec.hand_target_m[2])
        body = spec.worldbody.add_body(name=self.OBJECT, pos=[0.0, 0.0, height])
        body.add_freejoint(name='object_root')
        mass = scenario.object.mass_kg
        half = self.object_half_length_m
        if scenario.object.kind == 'table':
            body.add_geom(name='object_top', type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, 0.3, 0.015],
                          pos=[0, 0, 0.0], mass=mass, contype=2, conaffinity=2, rgba=[0.55, 0.35, 0.2, 1])
            for sx in (-1, 1):
                for sy in (-1, 1):
                    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.3, 0],
                                  pos=[sx * (half - 0.05), sy * 0.25, -0.3], mass=1e-3,
                                  contype=0, conaffinity=0, rgba=[0.45, 0.3, 0.15, 1])
        else:   # bar with a vertical handle at each end
            body.add_geom(name='object_top', type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.025, half, 0],
                          quat=[math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0], mass=mass,
                          contype=2, conaffinity=2, rgba=[0.3, 0.3, 0.35, 1])
            for sx in (-1, 1):
                body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.02, 0.12, 0],
                              pos=[sx * half, 0, 0], mass=1e-3, contype=0, conaffinity=0, rgba=[0.2, 0.2, 0.2, 1])
        for r in robots:
            for side, hand in zip(('left', 'right'), r.robot.hand_frames, strict=True):
                spec.add_equality(name=f'grasp_{r.name}_{side}', type=mujoco.mjtEq.mjEQ_WELD,
                                  objtype=mujoco.mjtObj.mjOBJ_BODY, name1=self.OBJECT, name2=f'{r.name}/{hand}',
                                  solref=[0.01, 1.0])
        for g in spec.geoms:     # obstacles collide with the object (group 2) as well as with the feet
            if g.name.startswith('obstacle'):
                g.contype, g.conaffinity = 3, 3
        return spec

    # -----------------------------------------------------------------------------------------

    def reset(self) -> None:
        """Robots standing at their placements, the object centred between the hands, welds at that pose."""
        super().reset()
        if not hasattr(self, '_welds'):
            return
        m, d = self.model, self.data
        hands = np.array([d.xpos[h] for _, _, _, h in self._welds])
        centre = hands.mean(axis=0)
        d.qpos[self._object_qpos:self._object_qpos + 3] = centre
        d.qpos[self._object_qpos + 3:self._object_qpos + 7] = [1, 0, 0, 0]
        mujoco.mj_forward(m, d)
        for _, _, eq, hand in self._welds:
            # relpose: pose of body2 (hand) in body1 (object); anchor at the hand origin
            pos = d.xpos[hand] - centre
            quat = d.xquat[hand].copy()
            m.eq_data[eq, 0:3] = 0.0
            m.eq_data[eq, 3:6] = pos
            m.eq_data[eq, 6:10] = quat
            m.eq_data[eq, 10] = 1.0
        self.grasp_lost = False

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, quaternion wxyz) of the object in the world."""
        d = self.data
        return d.xpos[self.object_body].copy(), d.xquat[self.object_body].copy()

    def object_yaw(self) -> float:
        w, x, y, z = self.object_pose()[1]
        return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def grasp_status(self) -> GraspStatus:
        """Largest hand-to-grasp-point distance; the grasp counts as lost beyond ``grasp_loss_error_m``."""
        m, d = self.model, self.data
        obj_pos = d.xpos[self.object_body]
        obj_rot = d.xmat[self.object_body].reshape(3, 3)
        worst = 0.0
        for _, _, eq, hand in self._welds:
            target = obj_pos + obj_rot @ m.eq_data[eq, 3:6]
            worst = max(worst, float(np.linalg.norm(d.xpos[hand] - target)))
        if worst > self.grasp_loss_error_m and not self.grasp_lost:
            self.grasp_lost = True
            for _, _, eq, _ in self._welds:   # a lost grasp lets go
                d.eq_active[eq] = 0
        return GraspStatus(kept=not self.grasp_lost, max_error_m=worst)

    def noisy_wrist_wrenches(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Left and right wrist wrenches (sensor frame) with the scenario's Gaussian noise."""
        st = self.state(name)
        s = self.scenario.sensors
        out = []
        for k in range(2):
            w = np.concatenate([st.wrist_force_n[k], st.wrist_torque_nm[k]])
            w[:3] += self._rng.normal(0.0, s.force_noise_std_n, 3) if s.force_noise_std_n > 0 else 0.0
            w[3:] += self._rng.normal(0.0, s.torque_noise_std_nm, 3) if s.torque_noise_std_nm > 0 else 0.0
            out.append(w)
        return out[0], out[1]
