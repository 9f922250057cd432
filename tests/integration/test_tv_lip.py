"""The time-varying LIP from the measured vertical hand force (an extension beyond the paper) on a mass change
during a carry, against the nominal f_z in the same test (coop_sim.tv_lip_compare, real world, roles, solvers)."""

from __future__ import annotations

import pytest

from coop_control.constants import GRAVITY_MPS2
from coop_control.lip import pendulum_frequency
from coop_control.robot_model import load_robot
from coop_sim.tv_lip_compare import case_scenario, run_case


@pytest.fixture(scope='module')
def mass_down_runs() -> tuple[dict, dict]:
    """10 -> 4 kg at t = 8 s, both robots walking at 0.05 m/s: (nominal, measured)."""
    scenario = case_scenario('mass_down')
    return run_case(scenario, 'nominal'), run_case(scenario, 'measured')


@pytest.mark.slow
def test_a_lighter_table_mid_carry_is_predicted_with_the_measured_load_and_carried_on(mass_down_runs):
    nominal, measured = mass_down_runs
    robot = load_robot()
    for run in (nominal, measured):
        assert run['completed'], run['end_reason']
        assert run['grasp_kept'] and run['hands_opened_s'] == {}
        assert not any(a['fallen'] for a in run['agents'].values())
    # the nominal model keeps the weighed 10 kg; the measured one predicts with the 4 kg the wrists now feel (half
    # of it on each robot; the weighing and the admittance's exchange leave a few per cent)
    weighed = pendulum_frequency(robot.mass_kg, robot.com_height_m, -0.5 * 10.0 * GRAVITY_MPS2)
    now = pendulum_frequency(robot.mass_kg, robot.com_height_m, -0.5 * 4.0 * GRAVITY_MPS2)
    assert now < 0.97 * weighed         # the two models differ by more than the tolerances below
    for agent in ('leader', 'follower'):
        assert nominal['agents'][agent]['eta_end_per_s'] == pytest.approx(weighed, rel=0.01)
        assert measured['agents'][agent]['eta_end_per_s'] == pytest.approx(now, rel=0.01)
        # the closed loop's observer estimates against the model its IS-MPC plans with
        assert measured['agents'][agent]['observer_eta_end_per_s'] == measured['agents'][agent]['eta_end_per_s']
        assert nominal['agents'][agent]['observer_eta_end_per_s'] == pytest.approx(weighed, rel=0.01)
        assert nominal['agents'][agent]['eta_profile_updates'] == 0
        assert measured['agents'][agent]['eta_profile_updates'] > 0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="issue 16's 'not worse on any case' is not met: the leader's 1st-percentile "
                                       'ZMP margin after the change, 0.9 mm measured against 11.1 mm nominal')
def test_the_measured_model_is_not_worse_after_the_change(mass_down_runs):
    nominal, measured = mass_down_runs
    for agent in ('leader', 'follower'):
        n, m = nominal['agents'][agent], measured['agents'][agent]
        assert m['zmp_margin_p1_m_after_fault'] >= n['zmp_margin_p1_m_after_fault'] - 0.5e-3
        assert m['com_error_rms_m_after_fault'] <= n['com_error_rms_m_after_fault'] + 2e-3


@pytest.mark.slow
def test_a_heavier_table_mid_carry_keeps_larger_zmp_margins_with_the_measured_model():
    """10 -> 16 kg at t = 8 s: both models carry it on; the measured one keeps each robot's contact ZMP further from
    the support polygon's edge after the change (minimum and 1st percentile)."""
    scenario = case_scenario('mass_up')
    nominal, measured = run_case(scenario, 'nominal'), run_case(scenario, 'measured')
    for run in (nominal, measured):
        assert run['completed'], run['end_reason']
        assert run['grasp_kept'] and run['hands_opened_s'] == {}
    for agent in ('leader', 'follower'):
        n, m = nominal['agents'][agent], measured['agents'][agent]
        assert not n['fallen'] and not m['fallen']
        assert m['zmp_margin_min_m_after_fault'] > n['zmp_margin_min_m_after_fault']
        assert m['zmp_margin_p1_m_after_fault'] > n['zmp_margin_p1_m_after_fault']
