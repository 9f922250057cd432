"""RobotModel: G1 in Pinocchio and MuJoCo from one URDF, frames, standing posture."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coop_control.robot_model import ROBOT_SPECS, load_robot


@pytest.fixture(scope='module')
def g1():
    return load_robot('g1')


def test_dimensions_and_names(g1):
    assert (g1.nq, g1.nv) == (36, 35)
    assert len(g1.joint_names) == 29 == len(g1.effort_limit_nm)
    assert g1.joint_names[0] == 'left_hip_pitch_joint'
    assert 30.0 < g1.mass_kg < 36.0
    for f in (*g1.sole_frames, *g1.hand_frames, g1.torso_frame):
        g1.frame_id(f)
    with pytest.raises(KeyError):
        load_robot('hrp4')
    assert 'g1' in ROBOT_SPECS


def test_standing_posture_geometry(g1):
    q = g1.q_standing
    soles = [g1.frame_placement(q, f) for f in g1.sole_frames]
    for s in soles:
        assert abs(s.translation[2]) < 1e-9
        assert np.allclose(s.rotation, np.eye(3), atol=1e-6)
    mid = 0.5 * (soles[0].translation + soles[1].translation)
    assert np.allclose(mid, 0.0, atol=1e-9)
    assert 0.2 < g1.foot_separation_m < 0.26
    assert 0.6 < g1.com_height_m < 0.72
    knee = q[7 + g1.joint_names.index('left_knee_joint')]
    assert knee > 0.5     # bent knees
    hands = np.array([g1.frame_placement(q, f).translation for f in g1.hand_frames])
    assert np.allclose(hands[:, 0], g1.spec.hand_target_m[0], atol=0.01)
    assert np.allclose(hands[:, 2], 0.80, atol=0.01)
    assert abs(hands[0, 1] - hands[1, 1] - 0.2) < 0.01
    joints = slice(7, g1.nq)                  # the free-flyer base has no limits
    lower, upper = g1.model.lowerPositionLimit[joints], g1.model.upperPositionLimit[joints]
    outside = [name for name, lo, v, hi in zip(g1.joint_names, lower, q[joints], upper, strict=True)
               if not lo <= v <= hi]
    assert not outside, f'standing posture outside the joint limits: {outside}'
    com = pin.centerOfMass(g1.model, g1.model.createData(), q)
    assert abs(com[2] - g1.com_height_m) < 1e-9


def test_mujoco_mass_matches(g1):
    from coop_sim.world import RobotPlacement, World

    w = World([RobotPlacement('a', g1)])
    body = w.model.body('a/pelvis').id
    assert abs(w.model.body_subtreemass[body] - g1.mass_kg) < 1e-6
    s = w.state('a')
    assert np.allclose(s.q_pinocchio(), g1.q_standing)
    # only the feet and the floor collide
    colliding = [w.model.geom(i).name for i in range(w.model.ngeom) if w.model.geom_contype[i]]
    assert sorted(colliding) == ['a/left_foot', 'a/right_foot', 'floor']


def _waist_pitch_torque_nm(robot, q, load_kg):
    """Static waist pitch torque holding ``load_kg`` hanging from both hands (rnea: the joint carries the upper
    body alone, so no contact forces are needed)."""
    m = robot.model
    d = m.createData()
    pin.framesForwardKinematics(m, d, q)
    fext = pin.StdVec_Force()
    for _ in range(m.njoints):
        fext.append(pin.Force.Zero())
    for name in robot.hand_frames:
        fid = robot.frame_id(name)
        jid = m.frames[fid].parentJoint
        local = d.oMi[jid].rotation.T @ np.array([0.0, 0.0, -0.5 * load_kg * 9.81])
        arm = d.oMi[jid].actInv(d.oMf[fid]).translation
        fext[jid] += pin.Force(local, np.cross(arm, local))
    z = np.zeros(m.nv)
    return float(pin.rnea(m, d, q, z, z, fext)[6 + robot.joint_names.index('waist_pitch_joint')])


def test_carrying_posture_leaves_waist_torque_margin_with_half_of_15_kg(g1):
    """The hands' grasp distance sets the load's lever about the waist pitch axis (35 N m): the grasp keeps 7.5 kg
    under 75 % of the limit standing (a grasp 25 cm ahead takes 30 N m, 86 %, and saturates it when walking)."""
    tau = _waist_pitch_torque_nm(g1, g1.q_standing, 7.5)
    limit = g1.effort_limit_nm[g1.joint_names.index('waist_pitch_joint')]
    assert abs(tau) < 0.75 * limit, (tau, limit)
    assert abs(tau) > abs(_waist_pitch_torque_nm(g1, g1.q_standing, 0.0)) + 10.0     # the load does count


def test_ankle_centred_zmp_offset(g1):
    """The IS-MPC box moves towards the heel as the load grows, to the middle of the CoP range the ankle pitch
    limit allows: |(m g + load) (x - x_ankle)| <= tau_max within the WBC's sole box."""
    from coop_control.agent import Agent, AgentParams

    agent = Agent(g1)
    ankle_x = -g1.sole_from_ankle_m[0]
    offsets = [agent.ankle_zmp_offset_m(-kg * 9.81) for kg in (0.0, 7.5, 15.0)]
    assert ankle_x < offsets[2] < offsets[1] < offsets[0] <= 0.0
    tau_max = g1.effort_limit_nm[g1.joint_names.index('left_ankle_pitch_joint')]
    weight = g1.mass_kg * 9.81 + 7.5 * 9.81
    front = ankle_x + tau_max / weight                     # the ankle limit, ahead; the sole box edge, behind
    back = -agent.wbc.p.cop_margin * 0.5 * g1.foot_box_size_m[0]
    assert abs(offsets[1] - 0.5 * (front + back)) < 1e-9
    assert agent.mpc.params.zmp_offset_x_m == offsets[0]          # built for the agent's nominal load (none)
    agent.set_vertical_hand_force(-7.5 * 9.81)
    assert agent.mpc.params.zmp_offset_x_m == offsets[1]
    off = Agent(g1, params=AgentParams(ankle_centred_zmp=False))
    assert off.mpc.params.zmp_offset_x_m == 0.0
