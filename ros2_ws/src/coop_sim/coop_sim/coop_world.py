"""The cooperative world of a scenario: humanoids holding one carried object, each at its own grasp.

ROS-free. Built on :class:`coop_sim.world.World` (robots, servos, wrist F/T sensors) with the object
added to the same ``MjSpec``: a free body (a table top, a long table, a bar with handles, a stretcher)
whose grasps are MuJoCo weld equality constraints between each hand and the object, set to the relative
pose of the standing grasp at reset. Frames: at t = 0 the object frame is the world frame; its x axis
points from the followers' end (back) to the leader's (front). Where each carrier stands and holds is
the scenario's (:attr:`coop_sim.scenario.Scenario.carrier_placements`, :mod:`coop_sim.objects`); without
a ``carriers:`` list, the paper's two: the follower at -x facing +x, the leader at +x facing -x.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from coop_control.constants import GRAVITY_MPS2
from coop_control.robot_model import RobotModel, grasp_posture, load_robot, one_handle_grasp_targets
from coop_control.rotations import rotation_z, yaw_of_quat_wxyz
from coop_control.wbc import ServoCommand
from coop_sim.objects import OBJECTS, STRETCHER_BED_M, STRETCHER_HANDLE_BAR_M, STRETCHER_HANDLE_GAP_M
from coop_sim.scenario import Scenario
from coop_sim.world import RobotPlacement, World


@dataclasses.dataclass(frozen=True)
class GraspStatus:
    kept: bool
    max_error_m: float
    error_by_agent_m: dict[str, float] = dataclasses.field(default_factory=dict)   # each carrier's worst hand

    @property
    def worst_agent(self) -> str:
        """The robot whose hand is furthest from its grasp point ('' without robots)."""
        return max(self.error_by_agent_m, key=self.error_by_agent_m.get, default='')


OBJECT_HALF_LENGTH_M = 0.5      # the paper's table and bar


def stance_distance_m(robot: RobotModel) -> float:
    """Distance from each robot's stance centre to the object centre at t = 0 (the paper's two carriers)."""
    return OBJECT_HALF_LENGTH_M + float(robot.spec.hand_target_m[0])


def _add_parts(body, mass_kg: float, parts: list[dict]) -> None:
    """Geoms sharing ``mass_kg`` by their volume (uniform density): MuJoCo takes the body's inertia from them."""
    def volume(p: dict) -> float:
        size = p['size']
        if p['type'] == mujoco.mjtGeom.mjGEOM_BOX:
            return 8.0 * size[0] * size[1] * size[2]
        return math.pi * size[0] ** 2 * 2.0 * size[1]      # a cylinder: radius, half length
    total = sum(volume(p) for p in parts)
    for p in parts:
        body.add_geom(**p, mass=mass_kg * volume(p) / total)


class CoopWorld(World):
    """The scenario's robot carriers, its object welded to their hands, and its obstacles."""

    OBJECT = 'object'

    def __init__(self, scenario: Scenario, robot: RobotModel | None = None, grasp_loss_error_m: float = 0.05):
        self.scenario = scenario
        self.robot_model = robot or load_robot('g1')
        self.grasp_loss_error_m = grasp_loss_error_m
        self.agents = scenario.robot_names
        self.followers = scenario.follower_names
        self.object_half_length_m = 0.5 * OBJECTS[scenario.object.kind].length_m
        self.stance_distance_m = stance_distance_m(self.robot_model)
        posture = None
        if scenario.object.grasp == 'one_handle':    # both hands one above the other on the bar's end handle
            posture = grasp_posture(self.robot_model, one_handle_grasp_targets(self.robot_model))
        places = {p.name: p for p in scenario.carrier_placements}
        placements = [RobotPlacement(a, self.robot_model, float(places[a].stance_xy[0]), float(places[a].stance_xy[1]),
                                     places[a].yaw_rad, posture) for a in self.agents]
        self._rng = np.random.default_rng(scenario.seed)
        super().__init__(placements, scenario.obstacles)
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
        self.human = HumanHands(self, scenario.leader.human) if scenario.leader.kind == 'human' else None
        self._torso_body = {a: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f'{a}/{self.robot_model.torso_frame}')
                            for a in self.agents}
        self._nominal_object_mass = (float(m.body_mass[self.object_body]), m.body_inertia[self.object_body].copy())
        self.reset()

    def _build_spec(self, robots, obstacles, timestep_s):  # noqa: D401 - extends World's spec
        spec = World._build_spec(robots, obstacles, timestep_s)
        scenario = self.scenario
        height = float(self.robot_model.spec.hand_target_m[2])
        body = spec.worldbody.add_body(name=self.OBJECT, pos=[0.0, 0.0, height])
        body.add_freejoint(name='object_root')
        mass = scenario.object.mass_kg
        half = self.object_half_length_m
        box, cylinder = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
        along_x = [math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0]      # a cylinder's axis turned onto x
        along_y = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0]      # and onto y
        wood, legs, metal = [0.55, 0.35, 0.2, 1], [0.45, 0.3, 0.15, 1], [0.3, 0.3, 0.35, 1]
        if scenario.object.kind == 'table':
            body.add_geom(name='object_top', type=box, size=[half, 0.3, 0.015],
                          pos=[0, 0, 0.0], mass=mass, contype=2, conaffinity=2, rgba=wood)
            for sx in (-1, 1):
                for sy in (-1, 1):
                    body.add_geom(type=cylinder, size=[0.02, 0.3, 0],
                                  pos=[sx * (half - 0.05), sy * 0.25, -0.3], mass=1e-3,
                                  contype=0, conaffinity=0, rgba=legs)
        elif scenario.object.kind == 'long_table':     # a 3 cm top on four legs, mass spread by volume
            half_width = 0.5 * OBJECTS['long_table'].width_m
            parts = [dict(name='object_top', type=box, size=[half, half_width, 0.015], pos=[0, 0, 0],
                          contype=2, conaffinity=2, rgba=wood)]
            parts += [dict(type=box, size=[0.025, 0.025, 0.3], contype=0, conaffinity=0, rgba=legs,
                           pos=[sx * (half - 0.08), sy * (half_width - 0.08), -0.315])
                      for sx in (-1, 1) for sy in (-1, 1)]
            _add_parts(body, mass, parts)
        elif scenario.object.kind == 'stretcher':     # a bed on two side poles, a transverse handle bar at each end
            bed_half = 0.5 * STRETCHER_BED_M[0]
            pole_y = 0.5 * STRETCHER_BED_M[1]
            parts = [dict(name='object_top', type=box, size=[bed_half, pole_y, 0.01], pos=[0, 0, 0],
                          contype=2, conaffinity=2, rgba=[0.2, 0.45, 0.3, 1])]
            parts += [dict(type=cylinder, size=[0.02, half, 0], pos=[0, sy * pole_y, 0], quat=along_x,
                           contype=0, conaffinity=0, rgba=metal) for sy in (-1, 1)]
            parts += [dict(type=cylinder, size=[0.02, 0.5 * STRETCHER_HANDLE_BAR_M, 0], quat=along_y,
                           pos=[sx * (bed_half + STRETCHER_HANDLE_GAP_M), 0, 0],
                           contype=0, conaffinity=0, rgba=metal) for sx in (-1, 1)]
            _add_parts(body, mass, parts)
        else:   # bar with a vertical handle at each end
            body.add_geom(name='object_top', type=cylinder, size=[0.025, half, 0],
                          quat=[math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0], mass=mass,
                          contype=2, conaffinity=2, rgba=metal)
            for sx in (-1, 1):
                body.add_geom(type=cylinder, size=[0.02, 0.12, 0],
                              pos=[sx * half, 0, 0], mass=1e-3, contype=0, conaffinity=0, rgba=[0.2, 0.2, 0.2, 1])
        for r in robots:
            for side, hand in zip(('left', 'right'), r.robot.hand_frames, strict=True):
                spec.add_equality(name=f'grasp_{r.name}_{side}', type=mujoco.mjtEq.mjEQ_WELD,
                                  objtype=mujoco.mjtObj.mjOBJ_BODY, name1=self.OBJECT, name2=f'{r.name}/{hand}',
                                  solref=[0.01, 1.0])
        if scenario.leader.kind == 'human':      # where the human's hands want the handles (drawn only)
            for side in ('left', 'right'):
                hand = spec.worldbody.add_body(name=f'human/{side}', mocap=True)
                hand.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.04, 0, 0], contype=0, conaffinity=0,
                              rgba=[0.9, 0.7, 0.6, 0.6])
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
        self.hands_opened_s: dict[str, float] = {}   # agent -> sim time its hands let go of the object
        self.data.eq_active[:] = 1
        if hasattr(self, '_nominal_object_mass'):        # back to the object's nominal mass and inertia
            self.model.body_mass[self.object_body] = self._nominal_object_mass[0]
            self.model.body_inertia[self.object_body] = self._nominal_object_mass[1]
        m, d = self.model, self.data
        hands = np.array([d.xpos[h] for _, _, _, h in self._welds])
        # the robots' hands where they stand, less where they hold the object (its frame): the object's centre
        planned = np.array([self.scenario.placement(a).hands_xy for a in self.agents]).reshape(-1, 2)
        centre = hands.mean(axis=0) - np.array([*planned.mean(axis=0), 0.0])
        d.qpos[self._object_qpos:self._object_qpos + 3] = centre
        d.qpos[self._object_qpos + 3:self._object_qpos + 7] = [1, 0, 0, 0]
        mujoco.mj_forward(m, d)
        self._version += 1
        for _, _, eq, hand in self._welds:
            # relpose: pose of body2 (hand) in body1 (object); anchor at the hand origin
            pos = d.xpos[hand] - centre
            quat = d.xquat[hand].copy()
            m.eq_data[eq, 0:3] = 0.0
            m.eq_data[eq, 3:6] = pos
            m.eq_data[eq, 6:10] = quat
            m.eq_data[eq, 10] = 1.0
        self.grasp_lost = False
        if self.human is not None:
            height = float(np.mean([m.eq_data[eq, 5] for _, _, eq, _ in self._welds]))
            self.human.reset(centre, [np.array([*xy, height]) for xy in self.scenario.placement('leader').hands_xy])

    def push_torso(self, agent: str, force_world_n: np.ndarray) -> None:
        """A force (world frame) on ``agent``'s torso from now on (zero: none); a ``push`` fault."""
        self.data.xfrc_applied[self._torso_body[agent], :3] = force_world_n

    def set_object_mass(self, mass_kg: float) -> None:
        """The object's mass becomes ``mass_kg``, its inertia scaled alike (an ``object_mass`` fault)."""
        m = self.model
        if abs(m.body_mass[self.object_body] - mass_kg) > 1e-12:
            scale = mass_kg / m.body_mass[self.object_body]
            m.body_mass[self.object_body] = mass_kg
            m.body_inertia[self.object_body] *= scale

    def release_grasp(self, agent: str) -> None:
        """``agent``'s hands let go of the object (its welds are deactivated); a second call changes nothing."""
        if agent in self.hands_opened_s:
            return
        for a, _, eq, _ in self._welds:
            if a == agent:
                self.data.eq_active[eq] = 0
        self.hands_opened_s[agent] = float(self.time_s)

    def hold_servos(self, name: str, kp_nm_per_rad: float = 300.0, kd_nms_per_rad: float = 10.0) -> None:
        """What a servo drive does when its command stream dies (``leader_crash``): hold the present joint
        positions stiffly, keeping the last feed-forward torque."""
        r = self.robots[name]
        last = self.last_commands.get(name)
        effort = last.effort if last is not None else np.zeros(len(r.joint_names))
        n = len(r.joint_names)
        self.apply_command(name, ServoCommand(r.joint_names, self.data.qpos[r.qpos_adr].copy(), np.zeros(n), effort,
                                              np.full(n, kp_nm_per_rad), np.full(n, kd_nms_per_rad)))

    def step(self, nstep: int | None = None) -> None:
        """One control period (``nstep``: that many physics steps); a human leader's hand forces are recomputed at
        every physics step."""
        if self.human is None:
            super().step(nstep)
            return
        for _ in range(self.substeps if nstep is None else nstep):
            self.human.apply()
            mujoco.mj_step(self.model, self.data)

    def set_human_twist(self, vx_mps: float, vy_mps: float, yaw_rate_rps: float) -> None:
        """Drive the human's hands from an input twist (object frame) from now on, instead of the profile."""
        if self.human is None:
            raise RuntimeError('this scenario has no human leader')
        self.human.twist = (float(vx_mps), float(vy_mps), float(yaw_rate_rps))

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, quaternion wxyz) of the object in the world."""
        d = self.data
        return d.xpos[self.object_body].copy(), d.xquat[self.object_body].copy()

    def object_yaw(self) -> float:
        return yaw_of_quat_wxyz(*self.object_pose()[1])

    def grasp_status(self) -> GraspStatus:
        """Largest hand-to-grasp-point distance; the grasp counts as lost beyond ``grasp_loss_error_m``, when a
        human's hand let go, or once :meth:`drop_object` was called."""
        m, d = self.model, self.data
        obj_pos = d.xpos[self.object_body]
        obj_rot = d.xmat[self.object_body].reshape(3, 3)
        by_agent = dict.fromkeys(self.agents, 0.0)
        for a, _, eq, hand in self._welds:
            if a in self.hands_opened_s:
                continue
            target = obj_pos + obj_rot @ m.eq_data[eq, 3:6]
            by_agent[a] = max(by_agent[a], float(np.linalg.norm(d.xpos[hand] - target)))
        worst = max(by_agent.values(), default=0.0)
        lost = self.grasp_lost
        if self.human is not None and self.human.released:
            lost = True
            worst = max(worst, self.human.max_stretch_m)
            by_agent['human'] = self.human.max_stretch_m
        return GraspStatus(kept=not (lost or worst > self.grasp_loss_error_m), max_error_m=worst,
                           error_by_agent_m=by_agent)

    def drop_object(self) -> None:
        """A lost grasp: every hand lets go of the object (all welds deactivated)."""
        self.grasp_lost = True
        for _, _, eq, _ in self._welds:
            self.data.eq_active[eq] = 0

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


class HumanHands:
    """A human leader's two compliant hands at the leader's grasp (``leader.kind: human``).

    Where the human wants each handle follows the scenario's velocity profile (the exact reference
    pose), or an input twist once :meth:`CoopWorld.set_human_twist` was called. Each hand is a
    spring-damper between that target and the handle, plus half of one carrier's share of the object's
    weight (times :attr:`load_share`, 1 unless a ``human_load`` fault lets part of it go); the wrists add a
    rotational spring keeping the object level. Forces are applied at the handle points
    (``qfrc_applied``), the targets are drawn as mocap spheres. A hand dragged further than
    ``release_m`` lets go (the grasp is lost).
    """

    def __init__(self, world: CoopWorld, spec):
        self.world, self.spec = world, spec
        m = world.model
        self.mocap = [m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f'human/{s}')]
                      for s in ('left', 'right')]
        self.twist: tuple[float, float, float] | None = None
        self._force = np.zeros(3)
        self._torque = np.zeros(3)
        self._vel6 = np.zeros(6)

    def reset(self, centre: np.ndarray, grasps: list[np.ndarray]) -> None:
        """The human's grasp points (object frame: the leader's, :attr:`Scenario.carrier_placements`), the object's
        initial centre."""
        self.centre0 = np.asarray(centre, dtype=float).copy()
        self.points = [np.asarray(g, dtype=float).copy() for g in grasps]
        self.pose = np.zeros(3)             # (x, y, yaw) of the human's intended object pose
        self._pose_t = 0.0
        self.twist = None
        self.released = False
        self.load_share = 1.0               # the part of its share of the weight the human carries (human_load)
        self.max_stretch_m = 0.0
        self.world.data.qfrc_applied[:] = 0.0
        self.apply(forces=False)

    def _target(self, t_s: float) -> tuple[np.ndarray, tuple[float, float, float]]:
        scenario = self.world.scenario
        if self.twist is None:
            return scenario.reference_pose(t_s), scenario.velocity_at(t_s)
        dt = t_s - self._pose_t
        x, y, yaw = self.pose
        vx, vy, wz = self.twist
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([x + (c * vx - s * vy) * dt, y + (s * vx + c * vy) * dt, yaw + wz * dt]), self.twist

    def apply(self, forces: bool = True) -> None:
        w = self.world
        m, d = w.model, w.data
        t = float(d.time)
        pose, twist = self._target(t)
        self.pose, self._pose_t = pose, t
        d.qfrc_applied[:] = 0.0
        x, y, yaw = pose
        R = rotation_z(yaw)
        centre = self.centre0 + np.array([x, y, w.scenario.lift_at(t)])
        v_centre = R @ np.array([twist[0], twist[1], 0.0])
        omega = np.array([0.0, 0.0, twist[2]])
        body = w.object_body
        obj_pos, obj_rot = d.xpos[body], d.xmat[body].reshape(3, 3)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, self._vel6, 0)
        ang, lin = self._vel6[:3], self._vel6[3:]
        sp = self.spec
        # its share of the object's weight (one carrier's), on each of its two hands
        weight_share = (0.5 * self.load_share * float(m.body_mass[w.object_body]) * GRAVITY_MPS2
                        / len(w.scenario.carrier_names))
        for k, g in enumerate(self.points):
            target = centre + R @ g
            target_v = v_centre + np.cross(omega, R @ g)
            d.mocap_pos[self.mocap[k]] = target
            point = obj_pos + obj_rot @ g
            v_point = lin + np.cross(ang, point - obj_pos)
            stretch = float(np.linalg.norm(target - point))
            self.max_stretch_m = max(self.max_stretch_m, stretch)
            if stretch > sp.release_m:
                self.released = True
            if not forces or self.released:
                continue
            self._force[:] = sp.stiffness_npm * (target - point) + sp.damping_nspm * (target_v - v_point)
            self._force[2] += weight_share
            mujoco.mj_applyFT(m, d, self._force, np.zeros(3), point, body, d.qfrc_applied)
        if forces and not self.released:      # level wrists: roll and pitch back to the target attitude
            err = _rotation_log(R @ obj_rot.T)
            self._torque[:2] = sp.rotational_stiffness_nmprad * err[:2] - sp.rotational_damping_nmsprad * ang[:2]
            self._torque[2] = 0.0
            mujoco.mj_applyFT(m, d, np.zeros(3), self._torque, obj_pos, body, d.qfrc_applied)


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of R (world frame)."""
    angle = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0))))
    if angle < 1e-9:
        return np.zeros(3)
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * math.sin(angle))
    return angle * axis
