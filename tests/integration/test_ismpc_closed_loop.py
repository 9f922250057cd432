"""IS-MPC (paper Sect. VI) in closed loop on the perturbed LIP with the disturbance observer: 10 s walks."""

from __future__ import annotations

import numpy as np
from lip_walks import DELTA, ETA, GAIT, HALF_BOX, W_TRUE, box_error, plan_at, walking_steps

from coop_control.ismpc import IsMpc, MpcParams, MpcState
from coop_control.lip import ExtendedLip
from coop_control.observer import DisturbanceObserver, ObserverParams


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
