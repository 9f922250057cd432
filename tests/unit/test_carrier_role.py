"""CarrierRole: the hands' world velocity reference carries the motion of the local frame F."""

from __future__ import annotations

import numpy as np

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
