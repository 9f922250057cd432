"""Whole-body QP: gravity compensation at equilibrium, friction cones, task priorities, warm starts."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from coop_control.constants import GRAVITY_MPS2
from coop_control.robot_model import load_robot
from coop_control.wbc import WbcParams, WbcTargets, WholeBodyController


@pytest.fixture(scope='module')
def g1():
    return load_robot('g1')


def standing_targets(robot, q, hands=None):
    m, d = robot.model, robot.model.createData()
    pin.framesForwardKinematics(m, d, q)
    soles = [d.oMf[robot.frame_id(f)] for f in robot.sole_frames]
    if hands is None:
        hands = np.array([d.oMf[robot.frame_id(f)].translation for f in robot.hand_frames])
    return WbcTargets(pin.centerOfMass(m, d, q).copy(), np.zeros(3), np.zeros(3), (True, True),
                      np.array([s.translation for s in soles]), np.array([s.rotation for s in soles]),
                      np.zeros((2, 6)), np.zeros((2, 6)), np.eye(3), hands)


def test_gravity_compensation_at_equilibrium(g1):
    wbc = WholeBodyController(g1, WbcParams())
    q, v = g1.q_standing, np.zeros(g1.nv)
    cmd = wbc.solve(q, v, standing_targets(g1, q))
    assert cmd.ok
    assert np.abs(cmd.qdd).max() < 1e-2
    # contact-consistent: rnea(q, 0, 0) = S^T tau + sum J_c^T w
    m, d = g1.model, g1.model.createData()
    g = pin.rnea(m, d, q, v, np.zeros(g1.nv))
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    jtw = sum(pin.getFrameJacobian(m, d, g1.frame_id(f), pin.LOCAL).T @ cmd.wrenches[k]
              for k, f in enumerate(g1.sole_frames))
    assert np.allclose(g[:6], jtw[:6], atol=0.05)
    assert np.allclose(cmd.effort, g[6:] - jtw[6:], atol=0.05)
    assert abs(cmd.wrenches[:, 2].sum() - g1.mass_kg * 9.81) < 0.05
    assert np.all(np.abs(cmd.effort) <= g1.effort_limit_nm)


def test_contact_forces_inside_friction_cone_when_pushing_com(g1):
    p = WbcParams()
    wbc = WholeBodyController(g1, p)
    q, v = g1.q_standing, np.zeros(g1.nv)
    t = standing_targets(g1, q)
    t.com_acceleration_mps2 = np.array([3.0, 2.0, 0.0])    # asks for large tangential forces
    cmd = wbc.solve(q, v, t)
    assert cmd.ok
    mu = p.friction_mu
    lx, ly = 0.5 * np.array(g1.foot_box_size_m[:2])
    for w in cmd.wrenches:
        fx, fy, fz, tx, ty, _ = w
        assert fz >= p.min_normal_force_n - 1e-4
        assert abs(fx) <= mu * fz + 1e-3 and abs(fy) <= mu * fz + 1e-3
        assert abs(tx) <= ly * fz + 1e-3 and abs(ty) <= lx * fz + 1e-3


def test_unreachable_hand_target_degrades_hand_not_balance(g1):
    wbc = WholeBodyController(g1, WbcParams())
    q, v = g1.q_standing, np.zeros(g1.nv)
    t = standing_targets(g1, q)
    t.hand_position_m = t.hand_position_m + np.array([2.0, 0.0, 1.0])   # 2.2 m away: out of reach
    cmd = wbc.solve(q, v, t)
    assert cmd.ok
    m, d = g1.model, g1.model.createData()
    pin.computeAllTerms(m, d, q, v)
    com_acc = d.Jcom @ cmd.qdd
    assert np.linalg.norm(com_acc) < 0.5           # CoM task barely disturbed
    assert abs(cmd.wrenches[:, 2].sum() - g1.mass_kg * 9.81) < 20.0


def test_warm_started_solves_with_joint_velocity_noise(g1):
    """Sixty warm-started solves with noisy joint velocities (timings: scripts/bench.sh): all solved, none failed,
    torques within their limits."""
    wbc = WholeBodyController(g1, WbcParams())
    q = g1.q_standing.copy()
    v = np.zeros(g1.nv)
    t = standing_targets(g1, q)
    rng = np.random.default_rng(0)
    for _ in range(60):
        v[6:] = 0.05 * rng.standard_normal(g1.nv - 6)
        cmd = wbc.solve(q, v, t)
        assert cmd.ok
        assert np.all(np.abs(cmd.effort) <= g1.effort_limit_nm)
    assert wbc.failures == 0


def test_posture_task_on_the_diagonal_equals_its_jacobian_form(g1):
    """The posture task adds its cost on the joint diagonal; that is ``w J^T J`` and ``-w J^T a`` of its selection
    Jacobian (checked against the generic task assembly)."""
    from coop_control.wbc_tasks import PostureTask, Task

    wbc = WholeBodyController(g1, WbcParams())
    q = g1.q_standing.copy()
    q[7:] += 0.1
    v = np.linspace(-0.2, 0.2, g1.nv)
    state, _, _ = wbc._kinematics(q, v)
    targets = standing_targets(g1, q)
    task = PostureTask(g1.q_standing, 0.5, 50.0, 14.0)
    H, g = np.zeros((wbc.n, wbc.n)), np.zeros(wbc.n)
    task.add_to_cost(H, g, state, targets)
    H_ref, g_ref = np.zeros_like(H), np.zeros_like(g)
    Task.add_to_cost(task, H_ref, g_ref, state, targets)
    np.testing.assert_allclose(H, H_ref, atol=1e-15)
    np.testing.assert_allclose(g, g_ref, atol=1e-12)
    assert np.count_nonzero(g[6:g1.nv]) == g1.nv - 6 and not g[:6].any()



def _realised_com_accelerations(g1, params, contact, zmp_offset):
    """(commanded, QP's J_com qdd, the contact forces' sum f / m - g) for a LIP CoM acceleration towards a ZMP at
    ``zmp_offset`` from the support centre, at the standing posture with nothing else asked for."""
    wbc = WholeBodyController(g1, params)
    q, v = g1.q_standing, np.zeros(g1.nv)
    t = standing_targets(g1, q)
    t.contact, t.hand_position_m = contact, None
    m, d = g1.model, g1.model.createData()
    pin.computeAllTerms(m, d, q, v)
    pin.updateFramePlacements(m, d)
    support = np.mean([t.foot_position_m[k, :2] for k in range(2) if contact[k]], axis=0)
    zmp = support + np.array(zmp_offset)
    a_cmd = np.zeros(3)
    a_cmd[:2] = GRAVITY_MPS2 / g1.com_height_m * (d.com[0][:2] - zmp)
    t.com_acceleration_mps2 = a_cmd
    cmd = wbc.solve(q, v, t)
    assert cmd.ok
    a_qdd = d.Jcom @ cmd.qdd
    forces = sum(d.oMf[g1.frame_id(f)].rotation @ cmd.wrenches[k, :3] for k, f in enumerate(g1.sole_frames))
    return a_cmd, a_qdd, forces / g1.mass_kg - np.array([0.0, 0.0, GRAVITY_MPS2])


@pytest.mark.parametrize('contact', [(True, True), (False, True)])
@pytest.mark.parametrize('zmp_offset', [(0.04, 0.0), (0.0, -0.02), (-0.02, 0.02)])
def test_realised_com_acceleration_is_the_commanded_one(g1, contact, zmp_offset):
    """The commanded CoM acceleration is the LIP's for a ZMP inside the support, ``g / z_c (c - p)``, with no other
    task asking for anything else (no hand targets, feet and torso where they are, standing posture): the QP's CoM
    acceleration ``J_com qdd`` and the one its contact forces give, ``sum f / m - g``, are the commanded one within
    10 % of its size per axis, in double and in single support (the LIP the IS-MPC plans with then holds), with the
    weights of :meth:`WbcParams.lip_tracking`."""
    a_cmd, a_qdd, a_forces = _realised_com_accelerations(g1, WbcParams.lip_tracking(), contact, zmp_offset)
    tol = 0.1 * np.linalg.norm(a_cmd)
    for a in (a_qdd, a_forces):
        assert np.all(np.abs(a[:2] - a_cmd[:2]) <= tol), (a, a_cmd)


def test_default_weights_do_not_realise_it(g1):
    """Under the default weights the angular momentum damping takes part of the commanded CoM acceleration: the same
    check fails in single support (so the check above can fail)."""
    a_cmd, a_qdd, _ = _realised_com_accelerations(g1, WbcParams(), (False, True), (0.04, 0.0))
    assert np.max(np.abs(a_qdd[:2] - a_cmd[:2])) > 0.1 * np.linalg.norm(a_cmd)
