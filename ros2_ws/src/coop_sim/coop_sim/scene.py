"""The ``/scene`` topic: a run's 3D scene as ``visualization_msgs/MarkerArray``, built from the recorded topics.

What Foxglove's 3D panel (or RViz) shows with no set-up: every robot link, the object and the obstacles as
primitives posed by the MuJoCo model of the scenario's world (a link's mesh drawn as its axis-aligned
bounding box in the mesh frame; boxes, spheres, cylinders and capsules as themselves), an arrow at each
robot's pelvis and at the object's frame, each agent's footstep plan (the support foot first, drawn darker),
its CoM and its ZMP (from ``gait_state``). Everything is in the ``world`` frame. Marker namespaces: the
agent's name (its links), ``object``, ``obstacles``, ``<agent>/pelvis``, ``object/frame``,
``<agent>/footsteps``, ``<agent>/com``, ``<agent>/zmp``.

Each message is the whole scene at one sim instant (a DELETEALL marker, then every marker), so a viewer
that seeks or joins late draws the right picture from the latest message alone. :class:`SceneSampler`
takes the per-tick topics (``joint_states`` and ``odom`` of every agent, rebuilt by the recorder from the sim's
sensor bundles, and ``/object/pose``) and makes a scene at every ``SCENE_PERIOD_NS`` of sim time once all of
that instant's messages are in; footstep plans and gait states are the latest received. It runs in the
recorder's process (``record_node --scene``), off the lockstep loop.

The robots' joint angles and base poses are put into the world model (``mujoco.mj_kinematics``), not
simulated: the scene needs no physics.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from coop_ros.cdr import header_stamp_ns
from coop_sim.coop_world import CoopWorld
from coop_sim.marker_cdr import MarkerFields, marker_array_cdr
from coop_sim.scenario import Scenario

SCENE_TOPIC = '/scene'
SCENE_TYPE = 'visualization_msgs/msg/MarkerArray'
SCENE_PERIOD_NS = 40_000_000          # 25 Hz of sim time (the per-tick topics stay at 100 Hz)
WORLD_FRAME = 'world'
OBJECT_FRAME_NS = 'object/frame'     # the arrow at the object's frame; each robot's: '<agent>/pelvis'
PENDING_STAMPS = 50                   # instants waiting for their last message before the oldest is dropped

# visualization_msgs/Marker constants (the message module is not needed to write the bytes)
ARROW, CUBE, SPHERE, CYLINDER = 0, 1, 2, 3
ADD, DELETEALL = 0, 3
_IDENTITY_POSE = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
ARROW_SCALE_M = (0.3, 0.02, 0.02)
FOOT_RGBA = {0: (0.2, 0.45, 0.9), 1: (0.9, 0.3, 0.25)}     # coop_msgs/Footstep LEFT, RIGHT
COM_RGBA = (0.1, 0.75, 0.2, 1.0)
ZMP_RGBA = (0.85, 0.2, 0.85, 1.0)
ARROW_RGBA = (1.0, 0.8, 0.0, 1.0)
COM_RADIUS_M = 0.035
ZMP_RADIUS_M = 0.025
FOOTSTEP_THICKNESS_M = 0.004


@dataclasses.dataclass(frozen=True)
class Primitive:
    """One drawn geom: marker type, namespace, size (m, the marker's scale), colour, and where it sits on its
    geom (offset in the geom frame: a mesh's bounding-box centre)."""

    geom: int
    marker_type: int
    ns: str
    scale_m: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    offset_m: tuple[float, float, float]


class SceneModel:
    """The MuJoCo world of a scenario, posed from recorded state (no physics is stepped)."""

    def __init__(self, scenario: Scenario):
        self.world = CoopWorld(scenario)
        self.agents = self.world.agents
        self.foot_size_m = tuple(float(v) for v in self.world.robot_model.foot_box_size_m)
        m = self.world.model
        self.pelvis_body = {a: int(m.jnt_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f'{a}/root')])
                            for a in self.agents}       # the floating base: the body of the free joint
        self.primitives = [p for g in range(m.ngeom) if (p := _primitive(m, g)) is not None]

    def set_state(self, robots: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
                  object_position_m: np.ndarray, object_quat_wxyz: np.ndarray) -> None:
        """Pose the model: per agent (joint positions in the robot's joint order, base position, base quaternion
        wxyz), and the object."""
        w = self.world
        d = w.data
        for agent, (q_joints, base_position_m, base_quat_wxyz) in robots.items():
            r = w.robots[agent]
            d.qpos[r.root_qpos:r.root_qpos + 3] = base_position_m
            d.qpos[r.root_qpos + 3:r.root_qpos + 7] = base_quat_wxyz
            d.qpos[r.qpos_adr] = q_joints
        d.qpos[w._object_qpos:w._object_qpos + 3] = object_position_m
        d.qpos[w._object_qpos + 3:w._object_qpos + 7] = object_quat_wxyz
        mujoco.mj_kinematics(w.model, d)

    def body_pose(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """(position, quaternion wxyz) of a body in the world, as posed by the last :meth:`set_state`."""
        d = self.world.data
        return d.xpos[body].copy(), d.xquat[body].copy()

    def primitive_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (n, 3) and quaternions wxyz (n, 4) of :attr:`primitives`."""
        d = self.world.data
        n = len(self.primitives)
        pos, quat = np.zeros((n, 3)), np.zeros((n, 4))
        for i, p in enumerate(self.primitives):
            R = d.geom_xmat[p.geom].reshape(3, 3)
            pos[i] = d.geom_xpos[p.geom] + R @ np.asarray(p.offset_m)
            mujoco.mju_mat2Quat(quat[i], d.geom_xmat[p.geom])
        return pos, quat


def _primitive(m: mujoco.MjModel, g: int) -> Primitive | None:
    """The marker drawing geom ``g``; None for the floor (the viewer has its grid) and the human's mocap hands
    (their targets are not recorded)."""
    body_name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or 'world'
    kind = int(m.geom_type[g])
    if kind == mujoco.mjtGeom.mjGEOM_PLANE or body_name.startswith('human/'):
        return None
    ns = 'obstacles' if body_name == 'world' else body_name.split('/')[0]
    size = m.geom_size[g]
    rgba = tuple(float(v) for v in m.geom_rgba[g])
    offset = (0.0, 0.0, 0.0)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        marker_type, scale = CUBE, 2.0 * size
    elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        marker_type, scale = SPHERE, np.full(3, 2.0 * size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        marker_type, scale = CYLINDER, np.array([2 * size[0], 2 * size[0], 2 * size[1]])
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        marker_type, scale = CYLINDER, np.array([2 * size[0], 2 * size[0], 2 * (size[1] + size[0])])
    elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        marker_type, scale = SPHERE, 2.0 * size
    else:                                   # a mesh (or anything else): its bounding box in the geom frame
        aabb = m.geom_aabb[g]
        marker_type, scale, offset = CUBE, 2.0 * aabb[3:6], tuple(float(v) for v in aabb[0:3])
    return Primitive(g, marker_type, ns, tuple(float(v) for v in scale), rgba, offset)


@dataclasses.dataclass
class AgentView:
    """What the scene draws of one agent besides its links: footstep plan, CoM, ZMP (latest received)."""

    footsteps: list[tuple[float, float, float, int]] = dataclasses.field(default_factory=list)  # x, y, yaw, foot
    com_m: np.ndarray | None = None
    zmp_m: np.ndarray | None = None


class SceneSampler:
    """Turns the sim's per-tick topics into scene messages at every ``period_ns`` of sim time.

    ``add(topic, data)`` takes one message's CDR bytes (as the recorder receives them) and returns the scenes
    completed by it, ``[(stamp_ns, MarkerArray CDR bytes)]``.
    """

    def __init__(self, model: SceneModel, period_ns: int = SCENE_PERIOD_NS):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        from coop_msgs.msg import FootstepPlan, GaitState
        from coop_ros.conversions import JointOrder

        if period_ns <= 0:
            raise ValueError(f'period_ns must be > 0, got {period_ns}')
        self.model, self.period_ns = model, int(period_ns)
        self.views = {a: AgentView() for a in model.agents}
        self._orders = {a: JointOrder(model.world.robots[a].joint_names) for a in model.agents}
        self._classes = {'/object/pose': PoseStamped}
        for a in model.agents:
            self._classes.update({f'/{a}/joint_states': JointState, f'/{a}/odom': Odometry,
                                  f'/{a}/footstep_plan': FootstepPlan, f'/{a}/gait_state': GaitState})
        self._per_tick = {'/object/pose'} | {f'/{a}/{n}' for a in model.agents for n in ('joint_states', 'odom')}
        self._pending: dict[int, dict[str, object]] = {}
        self._latest: dict[str, bytes] = {}
        self._last_ns = -1
        self.built = 0
        self._markers = _MarkerSet(model)

    @property
    def topics(self) -> frozenset[str]:
        """Every topic the sampler reads."""
        return frozenset(self._classes)

    def add(self, topic: str, data: bytes) -> list[tuple[int, bytes]]:
        from rclpy.serialization import deserialize_message

        cls = self._classes.get(topic)
        if cls is None:
            return []
        if topic not in self._per_tick:       # plans and gait states: the latest, read when a scene is drawn
            self._latest[topic] = data
            return []
        stamp = header_stamp_ns(data)
        if stamp % self.period_ns or stamp <= self._last_ns:      # not a scene instant, or already drawn
            return []
        parts = self._pending.setdefault(stamp, {})
        parts[topic] = deserialize_message(data, cls)
        if len(parts) < len(self._per_tick):
            while len(self._pending) > PENDING_STAMPS:
                self._pending.pop(min(self._pending))
            return []
        del self._pending[stamp]
        for old in [s for s in self._pending if s < stamp]:
            del self._pending[old]
        self._last_ns = stamp
        markers = self._scene(parts)
        if markers is None:
            return []
        self.built += 1
        return [(stamp, marker_array_cdr(stamp, WORLD_FRAME, markers))]

    def _note(self, topic: str, msg) -> None:
        """Keep what the scene draws of an agent's footstep plan or gait state."""
        agent = topic.split('/')[1]
        view = self.views[agent]
        if topic.endswith('footstep_plan'):
            view.footsteps = [(s.x, s.y, s.theta, int(s.foot)) for s in msg.steps]
        else:
            view.com_m = np.array([msg.com.x, msg.com.y, msg.com.z])
            view.zmp_m = np.array([msg.zmp.x, msg.zmp.y, msg.zmp.z])

    def _scene(self, parts: dict[str, object]) -> list[MarkerFields] | None:
        from rclpy.serialization import deserialize_message

        from coop_ros.conversions import odometry_arrays

        for topic, data in self._latest.items():
            self._note(topic, deserialize_message(data, self._classes[topic]))
        self._latest.clear()

        robots = {}
        for a in self.model.agents:
            joints = self._orders[a].joint_state_arrays(parts[f'/{a}/joint_states'])
            base = odometry_arrays(parts[f'/{a}/odom'])
            if joints is None or base is None:
                return None
            robots[a] = (joints[0], base[0], base[1])
        pose = parts['/object/pose'].pose
        p, o = pose.position, pose.orientation
        self.model.set_state(robots, np.array([p.x, p.y, p.z]), np.array([o.w, o.x, o.y, o.z]))
        return self._markers.scene(self.views)


class _MarkerSet:
    """The scene's markers as :class:`MarkerFields` (the geoms' kinds, sizes and colours fixed once)."""

    def __init__(self, model: SceneModel):
        self.model = model
        self._geoms = [(p.ns, p.geom, p.marker_type, p.scale_m, p.rgba) for p in model.primitives]
        frames = [(f'{a}/pelvis', model.pelvis_body[a]) for a in model.agents]
        self._arrows = frames + [(OBJECT_FRAME_NS, model.world.object_body)]

    def scene(self, views: dict[str, AgentView]) -> list[MarkerFields]:
        pos, quat = self.model.primitive_poses()
        poses = np.hstack([pos, quat]).tolist()
        markers = [MarkerFields('', 0, ARROW, DELETEALL, _IDENTITY_POSE, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0))]
        for (ns, geom, kind, scale, rgba), pose in zip(self._geoms, poses, strict=True):
            markers.append(MarkerFields(ns, geom, kind, ADD, pose, scale, rgba))
        for ns, body in self._arrows:
            position, quat_wxyz = self.model.body_pose(body)
            markers.append(MarkerFields(ns, 0, ARROW, ADD, (*position, *quat_wxyz), ARROW_SCALE_M, ARROW_RGBA))
        length, width, _ = self.model.foot_size_m
        for a, view in views.items():
            for k, (x, y, yaw, foot) in enumerate(view.footsteps):
                rgba = (*FOOT_RGBA.get(foot, (0.5, 0.5, 0.5)), 0.9 if k == 0 else 0.45)
                pose = (x, y, 0.5 * FOOTSTEP_THICKNESS_M, math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
                markers.append(MarkerFields(f'{a}/footsteps', k, CUBE, ADD, pose,
                                            (length, width, FOOTSTEP_THICKNESS_M), rgba))
            for name, point, radius, rgba in (('com', view.com_m, COM_RADIUS_M, COM_RGBA),
                                              ('zmp', view.zmp_m, ZMP_RADIUS_M, ZMP_RGBA)):
                if point is not None:
                    markers.append(MarkerFields(f'{a}/{name}', 0, SPHERE, ADD, (*point, 1.0, 0.0, 0.0, 0.0),
                                                (2 * radius,) * 3, rgba))
        return markers
