"""IS-MPC (paper Sect. VI): the optimum against the paper's QP, the stability constraint, the moving box, fallback,
parameters (the closed loops are in tests/integration/test_ismpc_closed_loop.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from lip_walks import DELTA, ETA, GAIT, HALF_BOX, W_TRUE, plan_at, walked_state, walking_steps

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, shift_footsteps
from coop_control.ismpc import IsMpc, MpcParams, MpcState, moving_box
from coop_control.lip import ExtendedLip, pendulum_frequency, time_varying_lip
from coop_control.params import ParameterError
from coop_control.rotations import rotation_2d


def test_coupled_and_split_formulations_agree():
    steps, prev0 = walking_steps()
    # a constant foot yaw of 0.3 rad with a 1e-7 rad wobble: split (loose tolerance) vs coupled (tight)
    steps = [Footstep(s.x, s.y, 0.3 + 1e-7 * (i % 2), s.foot, s.t_start_s, s.duration_s) for i, s in enumerate(steps)]
    prev0 = Footstep(0.0, 0.0, 0.3, Foot.LEFT, prev0.t_start_s, prev0.duration_s)
    plan = plan_at(steps, prev0, 2.15)
    state = walked_state(steps, prev0, 2.15)
    split = IsMpc(MpcParams(yaw_tolerance_rad=1e-3), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    coupled = IsMpc(MpcParams(), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    assert split.ok and coupled.ok and coupled.coupled and not split.coupled
    np.testing.assert_allclose(split.zmp_trajectory, coupled.zmp_trajectory, atol=1e-4)
    np.testing.assert_allclose(split.com, coupled.com, atol=1e-8)


def test_result_is_one_lip_step_and_meets_the_stability_constraint():
    steps, prev0 = walking_steps()
    plan = plan_at(steps, prev0, 3.0)
    state = walked_state(steps, prev0, 3.0)
    state.com_velocity_xy = state.com_velocity_xy + 0.01     # off the nominal path
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    w = np.array([0.1, -0.05])
    res = mpc.step(3.0, state, plan, w)
    assert res.ok and not res.fallback and res.status == 'solved'
    lip = ExtendedLip(ETA, DELTA)
    nxt = lip.step(np.stack([state.com_xy, state.com_velocity_xy, state.zmp_xy]), res.zmp_velocity, w)
    np.testing.assert_allclose(np.stack([res.com, res.com_velocity, res.zmp]), nxt, atol=1e-12)
    np.testing.assert_allclose(res.com_acceleration, ETA**2 * (res.com - res.zmp) + w, atol=1e-12)
    # stability constraint, integrated numerically: eta int_0^T e^{-eta s} z ds + c = x_u + w / eta^2
    n = mpc.horizon_samples
    fine = 50
    z = np.vstack([state.zmp_xy, res.zmp_trajectory])
    s_fine = np.linspace(0.0, n * DELTA, n * fine + 1)
    z_fine = np.stack([np.interp(s_fine, DELTA * np.arange(n + 1), z[:, a]) for a in range(2)], 1)
    integral = np.trapezoid(ETA * np.exp(-ETA * s_fine)[:, None] * z_fine, s_fine, axis=0)
    tail_n = 2000
    centres, _ = moving_box(plan, 3.0 + n * DELTA, tail_n * fine + 1, DELTA / fine, GAIT.double_support_s)
    s_tail = n * DELTA + DELTA / fine * np.arange(tail_n * fine + 1)
    tail = np.trapezoid(ETA * np.exp(-ETA * s_tail)[:, None] * centres, s_tail, axis=0)
    x_u = state.com_xy + state.com_velocity_xy / ETA
    np.testing.assert_allclose(integral + tail, x_u + w / ETA**2, atol=2e-5)
    # and the planned ZMP stays inside the (rotated) box on every sample
    centres_h, yaws_h = moving_box(plan, 3.0 + DELTA, n, DELTA, GAIT.double_support_s)
    np.testing.assert_allclose(res.box_centres, centres_h)
    assert np.all(np.abs(res.zmp_trajectory - centres_h) <= HALF_BOX + 1e-6)


def test_moving_box_conventions():
    steps, prev0 = walking_steps(stand_s=0.6)
    plan = plan_at(steps, prev0, 0.7)      # s0 = first left step starting at 0.6 s, previous = the midpoint
    ds = GAIT.double_support_s
    centres, yaws = moving_box(plan, 0.6, 61, 0.01, ds)
    np.testing.assert_allclose(centres[0], plan.previous.position)
    np.testing.assert_allclose(centres[10], (plan.previous.position + plan.steps[0].position) / 2)
    np.testing.assert_allclose(centres[20:60], np.repeat(plan.steps[0].position[None], 40, 0))
    np.testing.assert_allclose(centres[60], plan.steps[0].position)  # next double support starts at s1
    # beyond the end of the plan: stays on the last footstep
    far, _ = moving_box(plan, plan.steps[-1].t_end_s + 5.0, 3, 0.01, ds)
    np.testing.assert_allclose(far, np.repeat(plan.steps[-1].position[None], 3, 0))
    # yaw slides during double support
    turn = FootstepPlan((Footstep(0.0, 0.1, 0.4, Foot.LEFT, 0.0, 0.6),),
                        Footstep(0.0, -0.1, 0.0, Foot.RIGHT, -0.6, 0.6))
    _, yaws = moving_box(turn, 0.0, 30, 0.01, ds)
    assert yaws[0] == pytest.approx(0.0) and yaws[10] == pytest.approx(0.2) and yaws[25] == pytest.approx(0.4)


def test_short_plan_is_extended_on_the_last_footstep():
    last = Footstep(0.3, 0.1, 0.0, Foot.LEFT, 0.0, 0.6)
    plan = FootstepPlan((last,), Footstep(0.25, -0.1, 0.0, Foot.RIGHT, -0.6, 0.6))
    state = MpcState(np.array([0.3, 0.1]), np.zeros(2), np.array([0.3, 0.1]))
    res = IsMpc(MpcParams(), GAIT, ETA).step(0.5, state, plan, np.zeros(2))
    assert res.ok
    np.testing.assert_allclose(res.zmp_trajectory, np.repeat([[0.3, 0.1]], 166, 0), atol=1e-4)


def test_fallback_on_nan_state_returns_finite_result():
    steps, prev0 = walking_steps()
    plan = plan_at(steps, prev0, 0.0)
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    good = mpc.step(0.0, MpcState(np.zeros(2), np.zeros(2), np.zeros(2)), plan, np.zeros(2))
    assert good.ok
    bad = mpc.step(0.01, MpcState(np.array([np.nan, 0.0]), np.zeros(2), np.zeros(2)), plan, np.zeros(2))
    assert bad.fallback and not bad.ok and 'non-finite' in bad.status
    for v in (bad.zmp_velocity, bad.com, bad.com_velocity, bad.com_acceleration, bad.zmp):
        assert np.all(np.isfinite(v))
    # a NaN before any good solve too
    fresh = IsMpc(MpcParams(), GAIT, ETA).step(0.0, MpcState(np.full(2, np.inf), np.zeros(2), np.zeros(2)), plan)
    assert fresh.fallback and np.all(np.isfinite(fresh.com))


def test_fallback_on_infeasible_constraint_uses_shifted_previous_solution():
    steps, prev0 = walking_steps()
    plan = plan_at(steps, prev0, 1.5)
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    state = MpcState(np.array([0.0, 0.0]), np.zeros(2), np.array([0.0, 0.1]))
    first = mpc.step(1.5, state, plan, np.zeros(2))
    assert first.ok
    # a DCM 1 m away from every reachable ZMP: the stability constraint cannot hold inside the box
    impossible = MpcState(np.array([1.0, 0.0]), np.array([2.0, 0.0]), first.zmp)
    res = mpc.step(1.51, impossible, plan, np.zeros(2))
    assert res.fallback and not res.ok and 'INFEASIBLE' in res.status.upper()
    np.testing.assert_allclose(res.zmp_trajectory[:-1], first.zmp_trajectory[1:])
    assert all(np.all(np.isfinite(v)) for v in (res.com, res.com_velocity, res.zmp, res.zmp_velocity))


def test_step_does_not_raise_on_garbage_plan():
    res = IsMpc(MpcParams(), GAIT, ETA).step(0.0, MpcState(np.zeros(2), np.zeros(2), np.zeros(2)), None)  # type: ignore[arg-type]
    assert res.fallback and res.status.startswith('error')
    assert np.all(np.isfinite(res.com))


def test_parameter_validation():
    with pytest.raises(ParameterError) as exc:
        IsMpc(MpcParams(horizon_samples=601), GAIT, ETA)      # P = 10 * 0.6 / 0.01 = 600
    assert exc.value.key == 'horizon_samples'
    IsMpc(MpcParams(horizon_samples=600), GAIT, ETA)
    with pytest.raises(ParameterError) as exc:
        IsMpc(MpcParams(horizon_samples=200), GaitParams(planned_steps=3), ETA)
    assert exc.value.key == 'horizon_samples'
    with pytest.raises(ParameterError) as exc:
        MpcParams.from_dict({'zmp_box_x_m': -0.07})
    assert exc.value.key == 'zmp_box_x_m'
    with pytest.raises(ParameterError) as exc:
        MpcParams.from_dict({'zmp_centre_weight': -1.0})
    assert exc.value.key == 'zmp_centre_weight'
    with pytest.raises(ParameterError) as exc:
        MpcParams.from_dict({'horizon_sample': 100})
    assert exc.value.key == 'horizon_sample'
    with pytest.raises(ParameterError) as exc:
        MpcParams.from_dict({'eps_abs': 0.0}, prefix='mpc')
    assert exc.value.key == 'mpc.eps_abs'


def _reference_optimum(state: MpcState, plan: FootstepPlan, t_s: float, w: np.ndarray, params: MpcParams):
    """The paper's IS-MPC QP (Sect. VI) written independently, in the ZMP velocities, solved by CasADi (qpOASES).

    Decision variables u = (xdot_z^k..k+C-1, ydot_z^k..k+C-1); z^{i+1} = z^k + delta sum_{l<=i} u^l. Cost
    sum_i |u^i|^2 + alpha |z^{i+1} - mb^{i+1}|^2; the ZMP in the rotated moving box on every sample; stability
    eta int_0^{C delta} e^{-eta tau} z dtau = x_u - c + w / eta^2, the integral of the piecewise-linear ZMP taken
    segment by segment and the tail c by quadrature of the moving box (held on the last footstep, then exact).
    Returns the optimal ZMP samples z^{k+1..k+C} (C, 2) and the first input.
    """
    import casadi as ca

    n, d, alpha = params.horizon_samples, CONTROL_PERIOD_S, params.zmp_centre_weight
    half = np.array([params.zmp_box_x_m, params.zmp_box_y_m]) / 2.0
    z0 = np.asarray(state.zmp_xy, dtype=float)
    mb, yaw = moving_box(plan, t_s + d, n, d, GAIT.double_support_s)
    integ = d * np.tril(np.ones((n, n)))                 # z^{i+1} - z^k = integ @ u, per axis
    zero = np.zeros((n, n))
    # cost u^T u + alpha sum_a |z0_a + integ u_a - mb_a|^2 = 1/2 u^T H u + g^T u + const
    h_axis = 2.0 * (np.eye(n) + alpha * integ.T @ integ)
    hessian = np.block([[h_axis, zero], [zero, h_axis]])
    gradient = np.concatenate([2.0 * alpha * integ.T @ (z0[a] - mb[:, a]) for a in range(2)])
    # moving box: R_mb^T (z^{i+1} - mb^{i+1}) within +-d_z / 2
    cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    box = np.block([[cos * integ, sin * integ], [-sin * integ, cos * integ]])
    offset = np.concatenate([cos[:, 0] * (z0[0] - mb[:, 0]) + sin[:, 0] * (z0[1] - mb[:, 1]),
                             -sin[:, 0] * (z0[0] - mb[:, 0]) + cos[:, 0] * (z0[1] - mb[:, 1])])
    # eta int_{i delta}^{(i+1) delta} e^{-eta tau} (z^i + u^i (tau - i delta)) dtau, summed over the horizon
    e = math.exp(-ETA * d)
    decay = e ** np.arange(n)
    start = d * (np.tril(np.ones((n, n))) - np.eye(n))   # z^i - z^k = start @ u
    row = (decay * (1.0 - e)) @ start + decay * (1.0 - e * (1.0 + ETA * d)) / ETA
    integral_of_z0 = float(np.sum(decay * (1.0 - e)))
    stability = np.block([[row[None, :], np.zeros((1, n))], [np.zeros((1, n)), row[None, :]]])
    t_end = plan.steps[-1].t_end_s + 1.0                 # the box is on the last footstep from here on
    s = np.linspace(n * d, t_end - t_s, int(round((t_end - t_s - n * d) / (d / 50))) + 1)
    centres, _ = moving_box(plan, t_s + s[0], len(s), s[1] - s[0], GAIT.double_support_s)
    tail = np.trapezoid(ETA * np.exp(-ETA * s)[:, None] * centres, s, axis=0) + math.exp(-ETA * s[-1]) * centres[-1]
    x_u = state.com_xy + state.com_velocity_xy / ETA
    rhs = x_u - tail + w / ETA**2 - integral_of_z0 * z0
    a = np.vstack([box, stability])
    lba = np.concatenate([np.repeat(-half, n) - offset, rhs])
    uba = np.concatenate([np.repeat(half, n) - offset, rhs])
    solver = ca.conic('reference_ismpc', 'qpoases', {'h': ca.DM(hessian).sparsity(), 'a': ca.DM(a).sparsity()},
                      {'printLevel': 'none', 'error_on_fail': True})
    sol = np.asarray(solver(h=hessian, g=gradient, a=a, lba=lba, uba=uba)['x']).ravel()
    z = z0 + np.stack([integ @ sol[:n], integ @ sol[n:]], 1)
    return z, np.array([sol[0], sol[n]])


@pytest.mark.parametrize('qp_solver', ['active_set', 'proxsuite'])
@pytest.mark.parametrize(('yaw_rate_radps', 'horizon_samples'), [(0.0, 166), (0.2, 60)])
def test_optimum_matches_an_independent_formulation(yaw_rate_radps, horizon_samples, qp_solver):
    """IsMpc (ZMP samples; its active set or ProxSuite) and the paper's QP in the ZMP velocities (CasADi) have the
    same optimum, pushed off the nominal path (some box rows active) and with a disturbance estimate: walking straight
    with the paper's C (x/y split), and turning (coupled) with a short horizon, where the tail c beyond it weighs
    more."""
    steps, prev0 = walking_steps(yaw_rate_radps=yaw_rate_radps)
    t = 3.0
    plan = plan_at(steps, prev0, t)
    state = walked_state(steps, prev0, t)
    state.com_velocity_xy = state.com_velocity_xy + np.array([0.08, -0.05])
    w = np.array([0.1, -0.05])
    params = MpcParams(horizon_samples=horizon_samples, qp_solver=qp_solver)
    mpc = IsMpc(params, GAIT, ETA)
    res = mpc.step(t, state, plan, w)
    assert res.ok and res.coupled == (yaw_rate_radps != 0.0)
    qps = 1 if res.coupled else 2
    if qp_solver == 'proxsuite':
        assert (mpc.qp_counts.closed_form, mpc.qp_counts.active_set, mpc.qp_counts.proxsuite) == (0, 0, qps)
    else:       # at least one QP with a bound active, none given to ProxSuite
        assert mpc.qp_counts.active_set >= 1 and mpc.qp_counts.closed_form + mpc.qp_counts.active_set == qps
    z_ref, u0_ref = _reference_optimum(state, plan, t, w, params)
    assert np.ptp(z_ref, axis=0).max() > 0.05              # a walking horizon, not a ZMP held in place
    offsets = np.einsum('kji,kj->ki', np.stack([rotation_2d(a) for a in res.box_yaws]), z_ref - res.box_centres)
    assert np.any(np.abs(offsets) > HALF_BOX - 1e-6)       # the optimum touches the moving box
    np.testing.assert_allclose(res.zmp_trajectory, z_ref, atol=1e-6)
    np.testing.assert_allclose(res.zmp_velocity, u0_ref, atol=1e-4)


@pytest.mark.parametrize('yaw_wobble', [0.0, 1e-7])      # split, coupled formulation
def test_soft_stability_constraint_equals_the_hard_one_where_it_can_hold(yaw_wobble):
    steps, prev0 = walking_steps()
    steps = [Footstep(s.x, s.y, 0.3 + yaw_wobble * (i % 2), s.foot, s.t_start_s, s.duration_s)
             for i, s in enumerate(steps)]
    prev0 = Footstep(0.0, 0.0, 0.3, Foot.LEFT, prev0.t_start_s, prev0.duration_s)
    plan, state = plan_at(steps, prev0, 2.15), walked_state(steps, prev0, 2.15)
    hard = IsMpc(MpcParams(), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    soft = IsMpc(MpcParams(stability_slack_weight=1e8), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    assert hard.ok and soft.ok and soft.coupled == hard.coupled == (yaw_wobble > 0)
    np.testing.assert_allclose(soft.zmp_trajectory, hard.zmp_trajectory, atol=1e-6)


@pytest.mark.parametrize('yaw_wobble', [0.0, 1e-7])
def test_soft_stability_constraint_plans_towards_a_state_the_boxes_cannot_bring_back(yaw_wobble):
    """Where the hard constraint is infeasible (the DCM far ahead of every box) the soft one still solves, with the
    ZMP at the front edge of the boxes (as far towards the DCM as they allow)."""
    steps, prev0 = walking_steps()
    steps = [Footstep(s.x, s.y, s.theta + yaw_wobble * (i % 2), s.foot, s.t_start_s, s.duration_s)
             for i, s in enumerate(steps)]
    plan = plan_at(steps, prev0, 1.5)
    state = MpcState(np.array([1.0, 0.0]), np.array([2.0, 0.0]), np.array([0.0, 0.1]))
    assert not IsMpc(MpcParams(), GAIT, ETA).step(1.5, state, plan, np.zeros(2)).ok
    mpc = IsMpc(MpcParams(stability_slack_weight=1e8), GAIT, ETA)
    res = mpc.step(1.5, state, plan, np.zeros(2))
    assert res.ok and not res.fallback
    front = res.box_centres[:, 0] + HALF_BOX * np.cos(res.box_yaws)
    np.testing.assert_allclose(res.zmp_trajectory[10:, 0], front[10:], atol=2e-3)


def _swaying_start(t_s: float, sway_mps: float) -> tuple[FootstepPlan, MpcState, float]:
    """Halfway between the feet in single support, swaying towards the next footstep's side at ``sway_mps``."""
    steps, prev0 = walking_steps()
    plan = plan_at(steps, prev0, t_s)
    side = plan.steps[1].foot.lateral_sign
    state = MpcState(np.array([plan.steps[0].x, 0.5 * plan.steps[0].y]), np.array([0.0, side * sway_mps]),
                     plan.steps[0].position.copy())
    return plan, state, side


def test_footstep_adaptation_captures_a_state_the_fixed_footsteps_cannot():
    """Swaying towards the next footstep's side faster than the planned gait (the next landing 0.25 s ahead): with
    the planner's footsteps the stability constraint cannot hold; with adaptation the next footsteps move outward,
    towards the DCM, within their kinematic region (d_a: 5 cm beyond the nominal width), and the QP is solved."""
    t = 1.95
    plan, state, side = _swaying_start(t, 0.16)
    assert not IsMpc(MpcParams(), GAIT, ETA).step(t, state, plan, np.zeros(2)).ok
    res = IsMpc(MpcParams(footstep_adaptation_m=(0.2, 0.2)), GAIT, ETA).step(t, state, plan, np.zeros(2))
    assert res.ok, res.status
    assert 0.01 < side * res.footstep_shift_xy[1] <= 0.5 * MpcParams().footstep_region_m[1] + 1e-9
    assert abs(res.footstep_shift_xy[0]) < 1e-3


def test_footstep_adaptation_finds_a_state_beyond_its_limits_out_of_reach_without_the_qp():
    """A faster sway, with the next footsteps allowed to move 2 cm only: the sums the boxes and the shift reach miss
    the stability constraint, which is decided without ProxSuite (finding such a QP infeasible took it seconds a
    tick after a push); the kinematic region, not the 20 cm a solve may move them, is what keeps it out of reach
    with wider limits."""
    t = 1.95
    plan, state, _ = _swaying_start(t, 0.3)
    res = IsMpc(MpcParams(footstep_adaptation_m=(0.02, 0.02)), GAIT, ETA).step(t, state, plan, np.zeros(2))
    assert not res.ok and 'adapted axis 1 out of reach' in res.status, res.status
    assert res.solve_ms == 0.0
    capped = IsMpc(MpcParams(footstep_adaptation_m=(0.2, 0.2)), GAIT, ETA).step(t, state, plan, np.zeros(2))
    assert not capped.ok and 'out of reach' in capped.status, capped.status
    wide = MpcParams(footstep_adaptation_m=(0.2, 0.2), footstep_region_m=(0.4, 0.5))
    assert IsMpc(wide, GAIT, ETA).step(t, state, plan, np.zeros(2)).ok


def test_footstep_adaptation_keeps_steps_moved_by_earlier_solves_in_their_kinematic_region():
    """The agent keeps each solve's shift in its plan, so shifts add up over ticks: the region bounds where
    ``steps[1]`` lies, not one solve's shift. With steps[1] already 4.5 cm outward, the sway that the 20 cm a solve
    may move would catch (with a region 5 times as wide) is out of reach: 0.5 cm are left."""
    t = 1.95
    plan, state, side = _swaying_start(t, 0.2)
    moved = shift_footsteps(plan, np.array([0.0, side * 0.045]))
    params = MpcParams(footstep_adaptation_m=(0.2, 0.2))
    res = IsMpc(params, GAIT, ETA).step(t, state, moved, np.zeros(2))
    assert not res.ok and 'out of reach' in res.status, res.status
    wide = IsMpc(dataclasses.replace(params, footstep_region_m=(0.4, 0.5)), GAIT, ETA).step(t, state, moved,
                                                                                            np.zeros(2))
    assert wide.ok, wide.status
    assert side * wide.footstep_shift_xy[1] > 0.005
    _, slower, _ = _swaying_start(t, 0.16)      # 3.3 cm from the planner's place catch it (the test above)
    back = IsMpc(params, GAIT, ETA).step(t, slower, shift_footsteps(plan, np.array([0.0, side * 0.02])), np.zeros(2))
    assert back.ok, back.status                 # 2 cm moved before, 3 cm left: caught inside the region
    local_y = side * (back.footstep_shift_xy[1] + side * 0.02 + plan.steps[1].y - plan.steps[0].y)
    assert local_y <= GAIT.step_width_m + 0.5 * params.footstep_region_m[1] + 1e-9


def test_footstep_adaptation_leaves_a_feasible_walk_nearly_as_planned():
    steps, prev0 = walking_steps()
    plan, state = plan_at(steps, prev0, 2.15), walked_state(steps, prev0, 2.15)
    fixed = IsMpc(MpcParams(), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    adapted = IsMpc(MpcParams(footstep_adaptation_m=(0.2, 0.2)), GAIT, ETA).step(2.15, state, plan, W_TRUE)
    assert fixed.ok and adapted.ok
    assert np.linalg.norm(adapted.footstep_shift_xy) < 0.01
    with pytest.raises(ParameterError, match='footstep_adaptation_m'):
        MpcParams(footstep_adaptation_m=(-0.1, 0.1))


def _walk_ticks(mpc: IsMpc, t0_s: float, ticks: int, w: np.ndarray, etas=None) -> list:
    """``ticks`` MPC ticks from the walked state at ``t0_s``, each started from the previous one's output."""
    steps, prev0 = walking_steps()
    state = walked_state(steps, prev0, t0_s)
    out = []
    for k in range(ticks):
        t = t0_s + k * DELTA
        if etas is not None:
            mpc.set_eta_profile(etas(k))
        res = mpc.step(t, state, plan_at(steps, prev0, t), w)
        assert res.ok
        out.append(res)
        state = MpcState(res.com, res.com_velocity, res.zmp)
    return out


def test_a_constant_measured_eta_profile_is_the_mpc_built_with_that_eta_bit_for_bit():
    w = np.array([0.1, -0.05])
    today = _walk_ticks(IsMpc(MpcParams(), GAIT, ETA), 2.0, 8, w)
    # told the measured force every tick, constant (the profile of eta_k all equal): today's MPC, bit for bit
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    measured = _walk_ticks(mpc, 2.0, 8, w, etas=lambda k: np.full(mpc.grid_samples, ETA))
    fields = ('zmp_trajectory', 'com', 'com_velocity', 'com_acceleration', 'zmp', 'zmp_velocity')
    for a, b in zip(today, measured, strict=True):
        for field in fields:
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    # after ticks on a varying force, back on a constant one: the same plans up to the solver's tolerance (the
    # in-place updates of the stability row leave nothing behind but the solver's warm state)
    ramp = ETA * (1.0 + 0.05 * np.linspace(0.0, 1.0, mpc.grid_samples))
    mpc.reset()
    _walk_ticks(mpc, 2.0, 3, w, etas=lambda k: ramp * (1.0 + 0.01 * k))
    mpc.reset()
    again = _walk_ticks(mpc, 2.0, 8, w, etas=lambda k: np.full(mpc.grid_samples, ETA))
    for a, b in zip(today, again, strict=True):
        for field in fields:
            np.testing.assert_allclose(getattr(a, field), getattr(b, field), rtol=0, atol=1e-9)


def test_a_time_varying_profile_meets_its_own_stability_condition_and_tends_to_the_constant_one():
    steps, prev0 = walking_steps()
    t = 3.0
    plan = plan_at(steps, prev0, t)
    state = walked_state(steps, prev0, t)
    w = np.array([0.1, -0.05])
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    heavier = pendulum_frequency(38.0, 0.75, -49.05 - 29.4)      # 6 kg more on the hands from 0.5 s on
    etas = np.where(DELTA * np.arange(mpc.grid_samples) < 0.5, ETA, heavier)
    mpc.set_eta_profile(etas)
    res = mpc.step(t, state, plan, w)
    assert res.ok and mpc.eta_now == ETA
    # the LIP with those etas from the start state, the planned ZMP over the horizon and the box centres after
    n = mpc.horizon_samples
    centres, _ = moving_box(plan, t, mpc.grid_samples + 1, DELTA, GAIT.double_support_s)
    z = np.vstack([state.zmp_xy, res.zmp_trajectory, centres[n + 1:]])
    a, b, e = time_varying_lip(etas, DELTA)
    s = np.stack([state.com_xy, state.com_velocity_xy, state.zmp_xy])
    for i in range(mpc.grid_samples):
        if i == n:      # the tail: the ZMP on the box centres from the horizon's end on
            s[2] = centres[n]
        s = a[i] @ s + np.outer(b[i], (z[i + 1] - s[2]) / DELTA) + np.outer(e[i], w)
    # ends on the stable manifold of the LIP that follows (the last centre held, eta held); a miss at the start
    # grows by exp(int eta dt) to the end
    miss = s[0] + s[1] / heavier - (z[-1] - w / heavier**2)
    assert np.all(np.abs(miss) * math.exp(-DELTA * etas.sum()) < MpcParams().eps_abs), miss   # the QP tolerance
    # the same MPC back on a constant profile plans as one built for it (to 1e-6 m: the one built for the heavier
    # load integrates its tail over fewer samples, 12 of its shorter time constants)
    mpc.set_eta_profile(np.full(mpc.grid_samples, heavier))
    mpc.reset()
    fresh = IsMpc(MpcParams(), GAIT, heavier)
    np.testing.assert_allclose(mpc.step(t, state, plan, w).zmp_trajectory, fresh.step(t, state, plan, w).zmp_trajectory,
                               atol=1e-6)
    with pytest.raises(ParameterError, match='etas'):
        mpc.set_eta_profile(np.full(3, ETA))


def _boxes_reach(q: np.ndarray, centres: np.ndarray, yaws: np.ndarray, half: np.ndarray, rhs: np.ndarray) -> bool:
    """Whether some ZMP plan inside the rotated boxes meets sum_i q_i z_i = rhs: a linear program (HiGHS)."""
    from scipy.optimize import linprog

    n = len(q)
    a_eq = np.zeros((2, 2 * n))
    a_eq[0, :n], a_eq[1, n:] = q, q
    rows, lo, hi = [], [], []
    for i, (c, yaw) in enumerate(zip(centres, yaws, strict=True)):
        for axis, u in enumerate(rotation_2d(float(yaw)).T):       # R^T z: the box frame's x, then y
            row = np.zeros(2 * n)
            row[i], row[n + i] = u
            rows.append(row)
            lo.append(u @ c - half[axis])
            hi.append(u @ c + half[axis])
    rows = np.array(rows)
    res = linprog(np.zeros(2 * n), A_ub=np.vstack([rows, -rows]), b_ub=np.concatenate([hi, -np.array(lo)]),
                  A_eq=a_eq, b_eq=rhs, bounds=(None, None), method='highs')
    return res.status == 0


@pytest.mark.parametrize('yaw_rate_radps', [0.0, 0.4])
def test_the_reach_test_skips_only_plans_the_boxes_cannot_meet(yaw_rate_radps):
    """The stability sums the boxes can reach (IsMpc._stability_unreachable) against a linear program over the same
    boxes, for right-hand sides spread around the reachable set: never a reachable one skipped; with the box yaw
    constant over the horizon every unreachable one away from the boundary caught without the QP, turning most."""
    steps, prev0 = walking_steps(yaw_rate_radps=yaw_rate_radps)
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    state = walked_state(steps, prev0, 2.15)
    res = mpc.step(2.15, state, plan_at(steps, prev0, 2.15), np.zeros(2))
    assert res.ok and res.coupled == (yaw_rate_radps > 0)
    centres, yaws, q = res.box_centres, res.box_yaws, mpc._q
    middle = q @ centres
    rng = np.random.default_rng(0)
    caught = missed = 0
    for _ in range(120):
        rhs = middle + rng.normal(scale=np.abs(q).sum() * HALF_BOX, size=2)
        unreachable = mpc._stability_unreachable(rhs, centres, np.cos(yaws), np.sin(yaws), not res.coupled)
        reachable = _boxes_reach(q, centres, yaws, mpc._half_box, rhs)
        assert not (unreachable and reachable), rhs
        caught += unreachable
        if not reachable and not unreachable:
            near_edge = any(_boxes_reach(q, centres, yaws, mpc._half_box, rhs + d)
                            for d in 1e-4 * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]]))
            missed += not near_edge
    assert 25 < caught < 95                       # both kinds of right-hand side were drawn
    assert missed == 0 if yaw_rate_radps == 0.0 else missed < 0.2 * caught


def test_an_unreachable_stability_constraint_is_reported_without_solving_the_qp():
    steps, prev0 = walking_steps()
    plan = plan_at(steps, prev0, 1.5)
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    first = mpc.step(1.5, MpcState(np.array([0.0, 0.0]), np.zeros(2), np.array([0.0, 0.1])), plan, np.zeros(2))
    assert first.ok
    solves = dataclasses.astuple(mpc.qp_counts)
    res = mpc.step(1.51, MpcState(np.array([1.0, 0.0]), np.array([2.0, 0.0]), first.zmp), plan, np.zeros(2))
    assert not res.ok and 'out of reach' in res.status
    assert dataclasses.astuple(mpc.qp_counts) == solves         # no QP solved, in any way
