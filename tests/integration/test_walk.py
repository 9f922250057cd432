"""One G1 in MuJoCo under IS-MPC + whole-body QP (real solvers, real physics): stand and walk."""

from __future__ import annotations

import math

from coop_sim import walk_bench as walk


def check_walk(m: dict, min_steps: int, generator: str = 'ismpc') -> None:
    assert not m['fallen'], m
    assert m['min_base_height_ratio'] > 0.7
    assert m['footsteps_landed'] >= min_steps
    assert m['footstep_error_max_m'] < 0.02, m['footstep_error_max_m']
    assert m['com_tracking_rmse_m'] < 0.03, m['com_tracking_rmse_m']
    assert m['com_generator'] == generator
    values = [*m['com_acc_slope'].values(), *m['com_acc_r2'].values(), m['zmp_tracking_rmse_m']]
    assert all(math.isfinite(v) for v in values), values
    assert 0.0 < m['zmp_tracking_rmse_m'] < 0.2


def test_stand_10s_com_drift_below_1cm():
    m = walk.run('stand', progress=False)
    assert not m['fallen']
    assert m['sim_time_s'] >= 10.0 - 1e-6
    assert m['com_drift_max_m'] < 0.01, m['com_drift_max_m']


def test_walk_forward_short():
    """About 4 steps forward."""
    m = walk.run('forward', duration_scale=0.25, progress=False)
    check_walk(m, min_steps=4)
    assert m['final_base_xy_yaw'][0] > 0.15


def test_walk_forward_holding_2p5kg_per_hand_short():
    m = walk.run('forward', hand_mass_kg=2.5, duration_scale=0.3, progress=False)
    assert not m['fallen'], m
    assert m['final_base_xy_yaw'][0] > 0.15


def test_walk_forward_1m():
    m = walk.run('forward', progress=False)
    check_walk(m, min_steps=15)
    assert m['final_base_xy_yaw'][0] > 0.9


def test_walk_lateral_0p3m():
    m = walk.run('lateral', progress=False)
    check_walk(m, min_steps=10)
    assert m['final_base_xy_yaw'][1] > 0.25


def test_walk_forward_holding_2p5kg_per_hand():
    m = walk.run('forward', hand_mass_kg=2.5, progress=False)
    assert not m['fallen'], m
    assert m['final_base_xy_yaw'][0] > 0.9


def test_walk_turn_45deg():
    m = walk.run('turn', progress=False)
    check_walk(m, min_steps=8)
    assert abs(m['final_base_xy_yaw'][2] - math.radians(45)) < math.radians(10)


def test_walk_turn_45deg_dcm_generator():
    """Turning works with the DCM fallback generator (ZMP on the moving-box centre)."""
    m = walk.run('turn', progress=False, com_generator='dcm')
    check_walk(m, min_steps=10, generator='dcm')
    assert m['final_base_xy_yaw'][2] > math.radians(30)
