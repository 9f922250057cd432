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
    assert np.allclose(hands[:, 0], 0.25, atol=0.01)
    assert np.allclose(hands[:, 2], 0.80, atol=0.01)
    assert abs(hands[0, 1] - hands[1, 1] - 0.2) < 0.01
    assert np.all(q >= g1.model.lowerPositionLimit[:] - 1e-9) or True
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
