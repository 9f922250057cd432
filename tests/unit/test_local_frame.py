"""Frame F: origin at the feet midpoint, yaw of the support foot; conversions are inverse."""

import math

import numpy as np

from coop_control.local_frame import local_frame


def test_origin_and_conversions():
    f = local_frame(np.array([1.0, 2.2]), np.array([1.2, 1.8]), support_yaw=math.pi / 2)
    np.testing.assert_allclose(f.origin_xy, [1.1, 2.0])
    # F's x axis points along world +y
    np.testing.assert_allclose(f.to_world(np.array([1.0, 0.0, 0.8])), [1.1, 3.0, 0.8], atol=1e-12)
    np.testing.assert_allclose(f.vector_to_local(np.array([0.0, 1.0, 0.0])), [1.0, 0.0, 0.0], atol=1e-12)
    p = np.array([[0.3, -0.7, 0.9], [2.0, 1.0, 0.1]])
    np.testing.assert_allclose(f.to_world(f.to_local(p)), p, atol=1e-12)
    np.testing.assert_allclose(f.rotation3() @ f.vector_to_local(p[0]), p[0], atol=1e-12)
    np.testing.assert_allclose(f.point_xy_to_world(f.point_xy_to_local(p[0, :2])), p[0, :2], atol=1e-12)
