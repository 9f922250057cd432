"""IS-MPC (paper Sect. VI): closed loop on the perturbed LIP with the disturbance observer, fallback, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, scripted_walk
from coop_control.ismpc import IsMpc, MpcParams, MpcState, moving_box
from coop_control.lip import ExtendedLip, pendulum_frequency
from coop_control.observer import DisturbanceObserver, ObserverParams
from coop_control.params import ParameterError

GAIT = GaitParams()
ETA = pendulum_frequency(38.0, 0.75, -49.05)     # HRP-4 carrying half of a 10 kg table
DELTA = 0.01
HALF_BOX = 0.035


def walking_steps(speed_mps: float = 0.1, duration_s: float = 10.0, yaw_rate_radps: float = 0.0,
                  stand_s: float = 1.0) -> tuple[list[Footstep], Footstep]:
    """A forward walk (``scripted_walk``) and the support before its first step."""
    steps = scripted_walk(GAIT, duration_s, speed_mps, yaw_rate_radps, stand_s)
    return steps, Footstep(0.0, 0.0, 0.0, Foot.LEFT, -GAIT.step_duration_s, GAIT.step_duration_s)


def plan_at(steps: list[Footstep], previous0: Footstep, t_s: float) -> FootstepPlan:
    """The F-step plan seen at ``t_s`` (the timeline convention of footstep.py)."""
    j = 0
    while j + 1 < len(steps) and t_s >= steps[j + 1].t_start_s:
        j += 1
    return FootstepPlan(tuple(steps[j:j + GAIT.planned_steps + 1]), previous0 if j == 0 else steps[j - 1])


def box_error(plan: FootstepPlan, t_s: float, zmp: np.ndarray) -> np.ndarray:
    centre, yaw = moving_box(plan, t_s, 1, DELTA, GAIT.double_support_s)
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    return np.array([[c, s], [-s, c]]) @ (zmp - centre[0])


def closed_loop(w_true: np.ndarray, use_observer: bool, yaw_rate_radps: float = 0.0, duration_s: float = 10.0):
    """Simulate the exact LIP with a constant unknown disturbance, IS-MPC fed by the observer (or w_hat = 0).

    Stops at the first box violation. Returns a dict of what the assertions need."""
    steps, prev0 = walking_steps(yaw_rate_radps=yaw_rate_radps, duration_s=duration_s)
    mpc = IsMpc(MpcParams(), GAIT, ETA)
    observer = DisturbanceObserver(ObserverParams(), ETA, DELTA)
    plant = ExtendedLip(ETA, DELTA)
    s = np.zeros((3, 2))
    out = {'violation_t': None, 'max_com_zmp_m': 0.0, 'w_hat_1s': None, 'fallbacks': 0, 'coupled': 0, 'ticks': 0}
    plan = None
    for k in range(int(round(duration_s / DELTA))):
        t = k * DELTA
        new = plan_at(steps, prev0, t)
        plan = new if plan is None or new.steps[0] != plan.steps[0] else plan
        w_hat = observer.update(s[0], s[1], s[2]) if use_observer else np.zeros(2)
        if k == 100:
            out['w_hat_1s'] = w_hat.copy()
        res = mpc.step(t, MpcState(s[0].copy(), s[1].copy(), s[2].copy()), plan, w_hat)
        assert np.all(np.isfinite(res.zmp_velocity)) and np.all(np.isfinite(res.com))
        out['fallbacks'] += res.fallback
        out['coupled'] += res.coupled
        out['ticks'] += 1
        s = plant.step(s, res.zmp_velocity, w_true)
        out['max_com_zmp_m'] = max(out['max_com_zmp_m'], float(np.linalg.norm(s[0] - s[2])))
        if np.any(np.abs(box_error(plan, t + DELTA, s[2])) > HALF_BOX + 1e-6) or not np.all(np.isfinite(s)):
            out['violation_t'] = t
            break
    out['final'] = s
    return out


def walked_state(steps: list[Footstep], prev0: Footstep, t_end_s: float) -> MpcState:
    """The LIP state after walking the plan without disturbance until ``t_end_s`` (a feasible state)."""
    mpc = IsMpc(MpcParams(yaw_tolerance_rad=1.0), GAIT, ETA)
    plant = ExtendedLip(ETA, DELTA)
    s = np.zeros((3, 2))
    for k in range(int(round(t_end_s / DELTA))):
        res = mpc.step(k * DELTA, MpcState(s[0], s[1], s[2]), plan_at(steps, prev0, k * DELTA), np.zeros(2))
        assert res.ok
        s = plant.step(s, res.zmp_velocity, np.zeros(2))
    return MpcState(s[0], s[1], s[2])


W_TRUE = np.array([0.3, -0.2])    # m/s^2; w / eta^2 = 2 cm / 1.4 cm of CoM offset


def test_closed_loop_with_observer_keeps_zmp_in_box_and_estimates_w():
    out = closed_loop(W_TRUE, use_observer=True)
    assert out['violation_t'] is None, f'ZMP left the box at t = {out["violation_t"]}'
    assert out['ticks'] == 1000
    assert out['fallbacks'] == 0
    assert out['max_com_zmp_m'] < 0.15
    np.testing.assert_allclose(out['w_hat_1s'], W_TRUE, rtol=0.1)
    assert out['final'][0, 0] > 0.7        # walked forward (~0.1 m/s after the standing second)


def test_closed_loop_without_observer_fails():
    out = closed_loop(W_TRUE, use_observer=False)
    assert out['violation_t'] is not None and out['violation_t'] < 10.0


def test_closed_loop_turning_uses_coupled_formulation():
    out = closed_loop(W_TRUE, use_observer=True, yaw_rate_radps=0.2, duration_s=5.0)
    assert out['violation_t'] is None
    assert out['fallbacks'] == 0
    assert out['coupled'] > 100
    assert out['max_com_zmp_m'] < 0.15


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
