"""The whole-body QP on one G1 in MuJoCo: an unreachable hand target does not topple the robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from coop_control.robot_model import load_robot
from coop_control.wbc import WbcParams, WbcTargets, WholeBodyController
from coop_sim.world import RobotPlacement, World


def test_unreachable_hand_target_keeps_the_robot_standing():
    """2 s with the hands pulled 2.2 m away: the robot keeps standing on both feet, its CoM where it was."""
    g1 = load_robot('g1')
    m, d = g1.model, g1.model.createData()
    q = g1.q_standing
    pin.framesForwardKinematics(m, d, q)
    soles = [d.oMf[g1.frame_id(f)] for f in g1.sole_frames]
    hands = np.array([d.oMf[g1.frame_id(f)].translation for f in g1.hand_frames]) + np.array([2.0, 0.0, 1.0])
    t = WbcTargets(pin.centerOfMass(m, d, q).copy(), np.zeros(3), np.zeros(3), (True, True),
                   np.array([s.translation for s in soles]), np.array([s.rotation for s in soles]),
                   np.zeros((2, 6)), np.zeros((2, 6)), np.eye(3), hands)
    wbc = WholeBodyController(g1, WbcParams())
    wbc.solve(q, np.zeros(g1.nv), t)
    w = World([RobotPlacement('r', g1)])
    for _ in range(200):
        s = w.state('r')
        cmd = wbc.solve(s.q_pinocchio(), s.v_pinocchio(), t)
        w.apply_command('r', cmd)
        w.step()
    s = w.state('r')
    assert s.base_position_m[2] > 0.9 * g1.q_standing[2]
    assert np.all(s.foot_contact)
    com = pin.centerOfMass(m, m.createData(), s.q_pinocchio())
    assert np.linalg.norm(com[:2] - t.com_position_m[:2]) < 0.02
