"""CarrierRole: the hands' world velocity reference carries the motion of the local frame F; F's yaw before walking."""

from __future__ import annotations

import numpy as np

from coop_control.agent import Measurement
from coop_control.constants import CONTROL_PERIOD_S
from coop_control.follower_role import FollowerRole
from coop_control.local_frame import LocalFrame
from coop_control.robot_model import load_robot


def test_frame_origin_velocity_is_the_motion_of_f_over_one_period():
    """``o_F'`` is F's origin displacement over the last control period (the hand targets ``o_F + R_F r`` move with
    it); zero on the first tick and after a gap; a change of R_F alone (a support change) is no velocity."""
    role = FollowerRole(load_robot('g1'))
    f0 = LocalFrame(np.array([0.3, -0.1]), 0.2)
    assert np.allclose(role._frame_origin_velocity(f0, 1.0), 0.0)
    role.frame, role._frame_t_s = f0, 1.0
    f1 = LocalFrame(np.array([0.302, -0.099]), 0.4)
    v = role._frame_origin_velocity(f1, 1.0 + CONTROL_PERIOD_S)
    np.testing.assert_allclose(v, [0.2, 0.1, 0.0], atol=1e-9)
    assert np.allclose(role._frame_origin_velocity(f1, 1.0 + 5 * CONTROL_PERIOD_S), 0.0)


def test_standing_frame_of_a_robot_facing_minus_x_faces_minus_x():
    """Before walking F takes the feet's mean yaw along the shorter arc: soles measured at -pi + 1e-3 and pi - 1e-3
    (a robot facing -x, as the carriers at an object's front end) give F's yaw +-pi, not their plain mean 0, which
    turns the hand targets o_F + R_F r by pi."""
    role = FollowerRole(load_robot('g1'))
    soles = np.array([[1.0, -0.1, 0.0], [1.0, 0.1, 0.0]])
    role.agent._measured = Measurement(np.zeros(3), np.zeros(3), soles, np.array([-np.pi + 1e-3, np.pi - 1e-3]))
    frame = role._frame_from_agent(0.1)
    assert abs(abs(frame.yaw) - np.pi) < 1e-6
    np.testing.assert_allclose(frame.to_world(np.array([0.2, 0.0, 0.0]))[:2], [0.8, 0.0], atol=1e-6)
