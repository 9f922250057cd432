"""The /scene markers, made from the messages the sim publishes, draw the sim's own world where it is."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest
from conftest import REPO_ROOT


def _tick_messages(world, stamp_ns: int) -> list[tuple[str, bytes]]:
    """What the sim node publishes of one tick (the scene's inputs), serialized."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from coop_ros.conversions import joint_state_msg, ns_to_time, odometry_msg

    out = []
    for agent in world.agents:
        st = world.state(agent)
        x, y, z, w = st.base_quat_xyzw
        out.append((f'/{agent}/joint_states', serialize_message(
            joint_state_msg(stamp_ns, st.joint_names, st.joint_positions, st.joint_velocities))))
        out.append((f'/{agent}/odom', serialize_message(
            odometry_msg(stamp_ns, st.base_position_m, np.array([w, x, y, z]), np.zeros(3), np.zeros(3)))))
    pos, quat = world.object_pose()
    pose = PoseStamped()
    pose.header.stamp = ns_to_time(stamp_ns)
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in pos)
    o = pose.pose.orientation
    o.w, o.x, o.y, o.z = (float(v) for v in quat)
    out.append(('/object/pose', serialize_message(pose)))
    return out


@pytest.fixture(scope='module')
def moved_world():
    """s2's world (obstacles) with the robots' joints and bases moved off their standing posture."""
    from coop_sim.coop_world import CoopWorld
    from coop_sim.scenario import load_scenario

    world = CoopWorld(load_scenario('s2'))
    rng = np.random.default_rng(3)
    for agent in world.agents:
        q = world.initial_q(agent)
        q[0:3] += rng.normal(0.0, 0.05, 3)
        q[7:] += rng.normal(0.0, 0.2, len(q) - 7)
        world.set_configuration(agent, q)
    d = world.data
    d.qpos[world._object_qpos:world._object_qpos + 3] += [0.3, -0.1, 0.05]
    mujoco.mj_kinematics(world.model, d)
    return world


def test_scene_puts_every_drawn_geom_where_the_sim_has_it(moved_world):
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import Marker, MarkerArray

    from coop_sim.scene import SCENE_PERIOD_NS, SceneModel, SceneSampler

    world = moved_world
    sampler = SceneSampler(SceneModel(world.scenario))
    out = []
    for topic, data in _tick_messages(world, 3 * SCENE_PERIOD_NS):
        out += sampler.add(topic, data)
    assert len(out) == 1 and out[0][0] == 3 * SCENE_PERIOD_NS
    scene = deserialize_message(out[0][1], MarkerArray)
    assert scene.markers[0].action == Marker.DELETEALL
    m, d = world.model, world.data
    by_key = {(mk.ns, mk.id): mk for mk in scene.markers[1:]}
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(m.ngeom)}
    # geoms drawn as themselves: at the sim's geom position exactly
    exact = [names[f'{a}/{s}_foot'] for a in world.agents for s in ('left', 'right')]
    exact += [names['object_top']] + [g for n, g in names.items() if n and n.startswith('obstacle')]
    assert len(exact) == 2 * len(world.agents) + 1 + len(world.scenario.obstacles) >= 7
    for g in exact:
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
        ns = 'obstacles' if body == 'world' else body.split('/')[0]
        p = by_key[(ns, g)].pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], d.geom_xpos[g], atol=1e-9)
    # a link's mesh is drawn as its bounding box: its centre lies within the mesh's bounding sphere
    meshes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    assert len(meshes) >= 60
    for g in meshes:
        agent = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])).split('/')[0]
        p = by_key[(agent, g)].pose.position
        assert np.linalg.norm(np.array([p.x, p.y, p.z]) - d.geom_xpos[g]) <= m.geom_rbound[g] + 1e-9
    for agent in world.agents:
        p = by_key[(f'{agent}/pelvis', 0)].pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], world.state(agent).base_position_m, atol=1e-12)


def test_scene_waits_for_every_message_of_an_instant_and_skips_other_ticks(moved_world):
    from coop_sim.scene import SCENE_PERIOD_NS, SceneModel, SceneSampler

    sampler = SceneSampler(SceneModel(moved_world.scenario))
    messages = _tick_messages(moved_world, SCENE_PERIOD_NS)
    for topic, data in messages[:-1]:
        assert sampler.add(topic, data) == []
    assert len(sampler.add(*messages[-1])) == 1
    assert all(sampler.add(t, b) == [] for t, b in messages)                      # the same instant again
    assert all(sampler.add(t, b) == [] for t, b in _tick_messages(moved_world, SCENE_PERIOD_NS + 10_000_000))
    assert sampler.add('/unrelated', b'') == []


def test_shipped_foxglove_layout_shows_the_scene_and_plots_recorded_fields():
    layout = json.loads((REPO_ROOT / 'docs' / 'foxglove_layout.json').read_text())
    assert {'configById', 'layout', 'globalVariables', 'userNodes', 'playbackConfig'} <= set(layout)

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])

    panels = leaves(layout['layout'])
    assert sorted(panels) == sorted(layout['configById'])
    assert {p.split('!')[0] for p in panels} == {'3D', 'Plot'}
    three_d = layout['configById']['3D!scene']
    assert three_d['topics']['/scene']['visible'] and three_d['followTf'] == 'world'
    paths = [s['value'] for p in panels if p.startswith('Plot') for s in layout['configById'][p]['paths']]
    assert any('odom.twist' in v for v in paths) and any('wrench' in v for v in paths)


def test_live_view_on_a_port_in_use_is_a_clear_error():
    import socket

    from coop_sim.live_view import LiveView, LiveViewError

    with socket.socket() as busy:
        busy.bind(('127.0.0.1', 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(LiveViewError, match=str(port)):
            LiveView(port=port)


def test_marker_bytes_are_what_rclpy_serializes():
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import Marker, MarkerArray

    from coop_ros.cdr import header_stamp_ns
    from coop_ros.conversions import ns_to_time
    from coop_sim.marker_cdr import MarkerFields, marker_array_cdr

    rng = np.random.default_rng(0)
    fields = [MarkerFields('', 0, 0, 3, (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), (0.0,) * 3, (0.0,) * 4)]
    for k, ns in enumerate(['a', 'leader/footsteps', 'obstacles', 'xy', 'follower/pelvis']):    # odd lengths: padding
        fields.append(MarkerFields(ns, 7 * k, k % 4, 0, tuple(rng.normal(size=7)), tuple(rng.random(3)),
                                   tuple(float(v) for v in np.float32(rng.random(4)))))
    stamp_ns = 12_345_678_901
    msg = MarkerArray()
    for f in fields:
        mk = Marker(ns=f.ns, id=f.id, type=f.type, action=f.action)
        mk.header.stamp, mk.header.frame_id = ns_to_time(stamp_ns), 'world'
        p, o = mk.pose.position, mk.pose.orientation
        p.x, p.y, p.z, o.w, o.x, o.y, o.z = f.pose
        mk.scale.x, mk.scale.y, mk.scale.z = f.scale
        mk.color.r, mk.color.g, mk.color.b, mk.color.a = f.rgba
        msg.markers.append(mk)
    mine, theirs = marker_array_cdr(stamp_ns, 'world', fields), serialize_message(msg)
    # the same layout (rclpy leaves its alignment padding uninitialised, so compare lengths and contents)
    assert len(mine) == len(theirs)
    assert deserialize_message(mine, MarkerArray) == msg
    assert header_stamp_ns(serialize_message(msg.markers[1])) == stamp_ns
