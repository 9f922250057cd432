"""MuJoCo world without ROS: N humanoids (name prefixes, placement poses), obstacles, joint servos, sensors.

Built with ``mujoco.MjSpec``: each robot's URDF (the same text Pinocchio loads, see
``coop_control.robot_model``) is parsed into its own spec, reduced to box feet (the only robot
geoms that collide), given a free joint, one servo actuator per joint, a site and a 6-axis
force/torque sensor at each wrist, then attached to the world under the prefix ``<name>/``.

Joint servo (applied by MuJoCo at every physics step): ``tau = effort + kp (q* - q) + kd (qd* - qd)``,
clipped to the joint's effort limit. It is a ``general`` actuator with gain 1 and affine bias
``-kp q - kd qd``; a command sets ``ctrl = effort + kp q* + kd qd*`` and the bias gains.

Frames and conventions: world z up. Base pose is the floating-base body (pelvis) origin;
``base_quat_xyzw`` is Pinocchio's/ROS order. ``base_linear_velocity_mps`` is in the world frame,
``base_angular_velocity_rps`` in the base frame (as MuJoCo's and Pinocchio's free flyers).
Wrist wrenches are MuJoCo force/torque sensors at the wrist site, in the site frame (the hand frame):
the force the hand exerts on the wrist is ``-force``... MuJoCo reports the interaction wrench
between the hand body and its parent, acting on the hand, expressed in the site frame.
Sole force/torque sensors: the ground contact wrench on each foot box (:meth:`World.foot_contact_wrenches`) in the
sole frame (the box's axes at the centre of its bottom face, the robot model's sole frame), torque about that point.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import mujoco
import numpy as np

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.obstacles import Obstacle
from coop_control.robot_model import RobotModel
from coop_control.rotations import matrix_from_quat_xyzw
from coop_control.sensors import SensorData, q_from_sensors
from coop_control.wbc import ServoCommand
from coop_control.zmp import wrench_in_frame

FLOOR_FRICTION = (1.0, 0.005, 0.0001)


@dataclasses.dataclass(frozen=True)
class RobotPlacement:
    """A robot to put in the world: unique name (prefix), model and initial base pose on the floor."""

    name: str
    robot: RobotModel
    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    posture: np.ndarray | None = None      # Pinocchio q in the robot's own frame; None: robot.q_standing


@dataclasses.dataclass
class RobotState(SensorData):
    """Sensor readout of one robot: what a controller gets (:class:`coop_control.sensors.SensorData`; wrist wrenches
    in the sensor frame, left then right) plus the simulator's ground truth of the feet (see the module docstring)."""

    joint_names: tuple[str, ...] = ()
    foot_contact: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2, dtype=bool))   # left, right
    foot_normal_force_n: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))

    def q_pinocchio(self) -> np.ndarray:
        """Pinocchio free-flyer configuration (base xyz, quat xyzw, joints)."""
        return q_from_sensors(self)[0]

    def v_pinocchio(self) -> np.ndarray:
        """Pinocchio free-flyer velocity (base linear and angular in the base frame, joints)."""
        return q_from_sensors(self)[1]


def robot_spec(robot: RobotModel) -> mujoco.MjSpec:
    """The robot alone as an MjSpec: box feet, free joint, servo actuators, wrist sites and F/T sensors."""
    spec = mujoco.MjSpec.from_string(robot.mujoco_urdf)
    ankles = set(robot.spec.ankle_frames)
    for g in list(spec.geoms):
        if g.contype or g.conaffinity:       # URDF collision geoms: only the feet keep (new) boxes
            spec.delete(g)
    box = np.array(robot.foot_box_size_m)
    for side, ankle in zip(('left', 'right'), robot.spec.ankle_frames, strict=True):
        body = spec.body(ankle)
        body.add_geom(name=f'{side}_foot', type=mujoco.mjtGeom.mjGEOM_BOX, size=0.5 * box,
                      pos=robot.spec.foot_box_centre_m, contype=1, conaffinity=1, condim=3,
                      friction=FLOOR_FRICTION, rgba=[0.8, 0.3, 0.2, 1.0])
    assert ankles.issubset({b.name for b in spec.bodies})
    root = spec.worldbody.first_body()
    root.add_freejoint(name='root')
    limits = dict(zip(robot.joint_names, robot.effort_limit_nm, strict=True))
    for j in spec.joints:
        if j.name in limits:
            j.armature = robot.spec.armature_kgm2
    for name in robot.joint_names:
        lim = float(limits[name])
        spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[1.0] + [0.0] * 9,
                          biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0.0] * 10,
                          forcelimited=1, forcerange=[-lim, lim], ctrllimited=0)
    for side, hand in zip(('left', 'right'), robot.hand_frames, strict=True):
        site = spec.body(hand).add_site(name=f'{side}_wrist', size=[0.01, 0.01, 0.01])
        spec.add_sensor(name=f'{side}_wrist_force', type=mujoco.mjtSensor.mjSENS_FORCE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site.name)
        spec.add_sensor(name=f'{side}_wrist_torque', type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site.name)
    return spec


class SimRobot:
    """Index bookkeeping of one robot inside the compiled world."""

    def __init__(self, world: World, placement: RobotPlacement):
        m, p = world.model, f'{placement.name}/'
        self.name = placement.name
        self.robot = placement.robot
        self.joint_names = placement.robot.joint_names
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, p + n) for n in self.joint_names]
        self.qpos_adr = np.array([m.jnt_qposadr[j] for j in jids])
        self.qvel_adr = np.array([m.jnt_dofadr[j] for j in jids])
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, p + 'root')
        self.root_qpos, self.root_qvel = m.jnt_qposadr[root], m.jnt_dofadr[root]
        self.root_body = int(m.jnt_bodyid[root])
        self.actuators = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, p + n)
                                   for n in self.joint_names])
        self.effort_limit = self.robot.effort_limit_nm.copy()
        sens = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f'{p}{s}_wrist_{k}')
                for s in ('left', 'right') for k in ('force', 'torque')]
        self.sensor_adr = [m.sensor_adr[s] for s in sens]
        self.foot_geoms = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f'{p}{s}_foot')
                                    for s in ('left', 'right')])
        self.hand_bodies = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, p + h)
                                     for h in self.robot.hand_frames])
        if min(jids) < 0 or min(self.actuators) < 0 or min(sens) < 0 or min(self.foot_geoms) < 0:
            raise RuntimeError(f'{self.name}: world is missing joints, actuators, sensors or feet')


class World:
    """A MuJoCo world hosting N robots; one control period (:data:`CONTROL_PERIOD_S`) is ``substeps`` physics
    steps of ``timestep_s``."""

    def __init__(self, robots: Sequence[RobotPlacement], obstacles: Sequence[Obstacle] = (),
                 timestep_s: float = 0.002):
        if len({r.name for r in robots}) != len(robots):
            raise ValueError('robot names must be unique')
        self.placements = tuple(robots)
        self.substeps = int(round(CONTROL_PERIOD_S / timestep_s))
        if abs(self.substeps * timestep_s - CONTROL_PERIOD_S) > 1e-12:
            raise ValueError(f'timestep_s = {timestep_s} does not divide the control period {CONTROL_PERIOD_S} s')
        self.spec = self._build_spec(robots, obstacles, timestep_s)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self.robots = {r.name: SimRobot(self, r) for r in robots}
        self.last_commands: dict[str, ServoCommand] = {}
        self._state_cache: dict[str, tuple[tuple[float, int], RobotState]] = {}
        self._feet_cache: dict[str, tuple[tuple[float, int], np.ndarray]] = {}
        self._contact_force = np.zeros(6)          # mj_contactForce's output (contact frame), reused
        self._subtree_cache: dict[str, tuple[tuple[float, int], None]] = {}
        self._version = 0            # bumped whenever the state changes without the time changing
        self._floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, 'floor')
        self._wrench = np.zeros(6)
        self.reset()

    @property
    def timestep_s(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def control_period_s(self) -> float:
        return self.timestep_s * self.substeps

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @staticmethod
    def _build_spec(robots: Sequence[RobotPlacement], obstacles: Sequence[Obstacle],
                    timestep_s: float) -> mujoco.MjSpec:
        spec = mujoco.MjSpec()
        spec.modelname = 'coop_world'
        spec.option.timestep = timestep_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.worldbody.add_geom(name='floor', type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1],
                                contype=1, conaffinity=1, friction=FLOOR_FRICTION, rgba=[0.9, 0.9, 0.9, 1])
        spec.worldbody.add_light(pos=[0, 0, 5], dir=[0, 0, -1])
        for k, ob in enumerate(obstacles):
            if ob.height_m <= 0:
                raise ValueError(f'obstacle {k}: a body in the world needs a height, got {ob.height_m!r}')
            quat = [math.cos(ob.yaw_rad / 2), 0, 0, math.sin(ob.yaw_rad / 2)]
            half_height_m = 0.5 * ob.height_m
            if ob.kind == 'cylinder':
                geom, size = mujoco.mjtGeom.mjGEOM_CYLINDER, [ob.radius_m, half_height_m, 0]
            else:
                geom, size = mujoco.mjtGeom.mjGEOM_BOX, [0.5 * s for s in ob.size_m]
            spec.worldbody.add_geom(name=f'obstacle{k}', type=geom, size=size, pos=[ob.x, ob.y, half_height_m],
                                    quat=quat)
        for r in robots:
            frame = spec.worldbody.add_frame(pos=[r.x_m, r.y_m, 0.0],
                                             quat=[math.cos(r.yaw_rad / 2), 0, 0, math.sin(r.yaw_rad / 2)])
            spec.attach(robot_spec(r.robot), prefix=f'{r.name}/', frame=frame)
        return spec

    def reset(self) -> None:
        """Every robot in its standing posture at its placement, at rest, zero commands."""
        self._version += 1
        mujoco.mj_resetData(self.model, self.data)
        for pl in self.placements:
            self.set_configuration(pl.name, self.initial_q(pl.name))
        mujoco.mj_forward(self.model, self.data)

    def initial_q(self, name: str) -> np.ndarray:
        """Pinocchio configuration of a robot's standing posture at its placement (world frame)."""
        pl = next(p for p in self.placements if p.name == name)
        q = (pl.robot.q_standing if pl.posture is None else np.asarray(pl.posture, dtype=float)).copy()
        c, s = math.cos(pl.yaw_rad), math.sin(pl.yaw_rad)
        q[0:2] = [pl.x_m + c * q[0] - s * q[1], pl.y_m + s * q[0] + c * q[1]]
        x, y, z, w = q[3:7]     # rotate the base quaternion by yaw
        qz = (math.sin(pl.yaw_rad / 2), math.cos(pl.yaw_rad / 2))
        q[3:7] = [qz[1] * x - qz[0] * y, qz[1] * y + qz[0] * x, qz[1] * z + qz[0] * w, qz[1] * w - qz[0] * z]
        return q

    def set_configuration(self, name: str, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Set a robot's state from Pinocchio (q, v) (call ``mujoco.mj_forward`` before reading sensors)."""
        self._version += 1
        r, d = self.robots[name], self.data
        d.qpos[r.root_qpos:r.root_qpos + 3] = q[0:3]
        d.qpos[r.root_qpos + 3:r.root_qpos + 7] = [q[6], q[3], q[4], q[5]]
        d.qpos[r.qpos_adr] = q[7:]
        d.qvel[r.root_qvel:r.root_qvel + 6] = 0.0
        d.qvel[r.qvel_adr] = 0.0
        if v is not None:
            R = matrix_from_quat_xyzw(q[3:7])          # Pinocchio's quaternion is xyzw
            d.qvel[r.root_qvel:r.root_qvel + 3] = R @ v[0:3]
            d.qvel[r.root_qvel + 3:r.root_qvel + 6] = v[3:6]
            d.qvel[r.qvel_adr] = v[6:]

    def apply_command(self, name: str, cmd: ServoCommand) -> None:
        """Load a joint command into the robot's servos (held until the next command)."""
        r, m = self.robots[name], self.model
        if cmd.names != r.joint_names:
            order = {n: i for i, n in enumerate(cmd.names)}
            idx = np.array([order[n] for n in r.joint_names])
            cmd = ServoCommand(r.joint_names, cmd.position[idx], cmd.velocity[idx], cmd.effort[idx],
                               cmd.kp[idx], cmd.kd[idx])
        self.last_commands[name] = cmd
        m.actuator_biasprm[r.actuators, 1] = -cmd.kp
        m.actuator_biasprm[r.actuators, 2] = -cmd.kd
        self.data.ctrl[r.actuators] = cmd.effort + cmd.kp * cmd.position + cmd.kd * cmd.velocity

    def set_wrist_wrench(self, name: str, side: int, force_world_n: np.ndarray,
                         torque_world_nm: np.ndarray | None = None) -> None:
        """A constant external wrench (world frame) on a hand body, e.g. to emulate holding a load."""
        b = self.robots[name].hand_bodies[side]
        self.data.xfrc_applied[b, :3] = force_world_n
        self.data.xfrc_applied[b, 3:] = 0.0 if torque_world_nm is None else torque_world_nm

    def step(self, nstep: int | None = None) -> None:
        """One control period: ``substeps`` physics steps with the servos applied at each (``nstep``: that many)."""
        n = self.substeps if nstep is None else nstep
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=n)

    def com_m(self, name: str) -> np.ndarray:
        """Ground truth: the robot's centre of mass (world frame), as MuJoCo computed it at the start of the last
        physics step (one ``timestep_s`` before :attr:`time_s`; exact after :meth:`reset`)."""
        return self.data.subtree_com[self.robots[name].root_body].copy()

    def com_velocity_mps(self, name: str) -> np.ndarray:
        """Ground truth: the velocity of the robot's centre of mass (world frame), at the instant of :meth:`com_m`."""
        self._subtree_velocities()
        return self.data.subtree_linvel[self.robots[name].root_body].copy()

    def angular_momentum(self, name: str) -> np.ndarray:
        """Ground truth: the robot's centroidal angular momentum L (kg m^2/s, world frame, about its CoM), at the
        instant of :meth:`com_m`."""
        self._subtree_velocities()
        return self.data.subtree_angmom[self.robots[name].root_body].copy()

    def _subtree_velocities(self) -> None:
        """MuJoCo's subtree linear velocities and angular momenta of every body, once per physics state."""
        self._once_per_state(self._subtree_cache, '', lambda _: mujoco.mj_subtreeVel(self.model, self.data))

    def hand_wrenches(self, name: str) -> np.ndarray:
        """Ground truth: (2, 6) the external wrench on each hand body (left, right: a grasp's weld, a load applied
        there): force (world frame) and moment about the robot's CoM (:meth:`com_m`), at the same instant."""
        r = self.robots[name]
        ext = self.data.cfrc_ext[r.hand_bodies]      # (torque about the tree's CoM, force), the wrist sensors' stage
        return np.concatenate([ext[:, 3:], ext[:, :3]], axis=1)

    def foot_contact_wrenches(self, name: str) -> np.ndarray:
        """Ground truth: (2, 6) the wrench every contact of the sole box (left, right) receives, summed per foot: force
        (world frame) and moment about the world origin, from the contact forces of the last physics step (computed
        once per physics state, like :meth:`state`; treat it as read-only)."""
        return self._once_per_state(self._feet_cache, name, self._contact_wrenches)

    def _contact_wrenches(self, name: str) -> np.ndarray:
        # plain floats per contact: a handful of contacts per sole, where numpy's per-call cost dominates
        r, d = self.robots[name], self.data
        wrench = [[0.0] * 6, [0.0] * 6]
        if d.ncon:
            contacts, f6 = d.contact, self._contact_force
            feet = r.foot_geoms
            frames, points = contacts.frame, contacts.pos
            for i, (g1, g2) in enumerate(contacts.geom.tolist()):
                for k in range(2):
                    if feet[k] != g1 and feet[k] != g2:
                        continue
                    mujoco.mj_contactForce(self.model, d, i, f6)
                    sign = 1.0 if g2 == feet[k] else -1.0     # the force acts on geom2
                    fn, ft1, ft2, tn, tt1, tt2 = (sign * x for x in f6.tolist())
                    # frame rows: normal (geom1 -> geom2), tangents; world = frame^T (contact-frame vector)
                    a0, a1, a2, b0, b1, b2, c0, c1, c2 = frames[i].tolist()
                    fx = a0 * fn + b0 * ft1 + c0 * ft2
                    fy = a1 * fn + b1 * ft1 + c1 * ft2
                    fz = a2 * fn + b2 * ft1 + c2 * ft2
                    px, py, pz = points[i].tolist()
                    w = wrench[k]
                    w[0] += fx
                    w[1] += fy
                    w[2] += fz
                    w[3] += (py * fz - pz * fy) + (a0 * tn + b0 * tt1 + c0 * tt2)     # p x f + frame^T t
                    w[4] += (pz * fx - px * fz) + (a1 * tn + b1 * tt1 + c1 * tt2)
                    w[5] += (px * fy - py * fx) + (a2 * tn + b2 * tt1 + c2 * tt2)
        return np.array(wrench)

    def state(self, name: str) -> RobotState:
        """The robot's sensor readout now (computed once per physics state; treat it as read-only)."""
        return self._once_per_state(self._state_cache, name, self._read_state)

    def _once_per_state(self, cache: dict, name: str, compute):
        """``compute(name)``, kept in ``cache`` until the physics state changes (time or :attr:`_version`)."""
        key = (float(self.data.time), self._version)
        cached = cache.get(name)
        if cached is not None and cached[0] == key:
            return cached[1]
        value = compute(name)
        cache[name] = (key, value)
        return value

    def _read_state(self, name: str) -> RobotState:
        r, d = self.robots[name], self.data
        qw = d.qpos[r.root_qpos + 3:r.root_qpos + 7]
        sd = d.sensordata
        feet = self.foot_contact_wrenches(name)
        normal = feet[:, 2]
        contact = normal > 1.0
        sole = [self._sole_pose(r, k) for k in range(2)]
        sole_ft = [wrench_in_frame(feet[k], *sole[k]) for k in range(2)]
        return RobotState(
            t_s=float(d.time), joint_names=r.joint_names,
            joint_positions=d.qpos[r.qpos_adr].copy(), joint_velocities=d.qvel[r.qvel_adr].copy(),
            base_position_m=d.qpos[r.root_qpos:r.root_qpos + 3].copy(),
            base_quat_xyzw=np.array([qw[1], qw[2], qw[3], qw[0]]),
            base_linear_velocity_mps=d.qvel[r.root_qvel:r.root_qvel + 3].copy(),
            base_angular_velocity_rps=d.qvel[r.root_qvel + 3:r.root_qvel + 6].copy(),
            wrist_force_n=np.array([sd[r.sensor_adr[0]:r.sensor_adr[0] + 3], sd[r.sensor_adr[2]:r.sensor_adr[2] + 3]]),
            wrist_torque_nm=np.array([sd[r.sensor_adr[1]:r.sensor_adr[1] + 3],
                                      sd[r.sensor_adr[3]:r.sensor_adr[3] + 3]]),
            sole_force_n=np.array([sole_ft[0][0], sole_ft[1][0]]),
            sole_torque_nm=np.array([sole_ft[0][1], sole_ft[1][1]]),
            foot_contact=contact, foot_normal_force_n=normal,
        )

    def _sole_pose(self, r: SimRobot, foot: int) -> tuple[np.ndarray, np.ndarray]:
        """(rotation, origin) of a sole frame: the foot box's axes, at the centre of its bottom face."""
        g = r.foot_geoms[foot]
        rot = self.data.geom_xmat[g].reshape(3, 3)
        return rot, self.data.geom_xpos[g] - self.model.geom_size[g][2] * rot[:, 2]     # box half sizes
