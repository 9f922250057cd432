"""Whole-body tracking and the observer's ground truth in the sim: the true w of eq. (1) from the hands' wrenches
agrees with the LIP's balance of the contact ZMP, and a short in-process carry reports every agent's tracking."""

from __future__ import annotations

import json
import math

import numpy as np

from coop_control.agent import Agent, AgentParams
from coop_control.lip import pendulum_frequency
from coop_control.robot_model import load_robot
from coop_sim.metrics import contact_zmp_xy, lip_disturbance_xy
from coop_sim.world import RobotPlacement, World


def test_true_w_of_a_standing_robot_with_a_hand_load_balances_its_contact_zmp():
    """Standing still with a load pulling its hands forward and down: the true w (hands' wrenches, eq. 1) is what
    holds the CoM off the contact ZMP, ``0 = eta^2 (c - z) + w``, and close to the agent's known-load estimate."""
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    hand_force = np.array([4.0, 1.0, -15.0])
    agent = Agent(robot, params=AgentParams(vertical_hand_force_n=2 * hand_force[2]))
    for side in (0, 1):
        world.set_wrist_wrench('r0', side, hand_force)
    eta = pendulum_frequency(robot.mass_kg, robot.com_height_m, 2 * hand_force[2])
    forces = np.tile(hand_force, (2, 1))
    true_w, balance, last = [], [], None
    for k in range(200):
        s = world.state('r0')
        com, velocity, momentum = world.com_m('r0'), world.com_velocity_mps('r0'), world.angular_momentum('r0')
        zmp = contact_zmp_xy(world.foot_contact_wrenches('r0'))
        hands = world.hand_wrenches('r0').sum(axis=0)
        if last is not None and k >= 150:
            dt = world.control_period_s
            true_w.append(lip_disturbance_xy(robot.mass_kg, eta, com, [(velocity[2] - last[0][2]) / dt],
                                             (momentum - last[1]) / dt, hands[:3], hands[3:], zmp)[0])
            balance.append(-eta**2 * (com[:2] - zmp))
        last = (velocity, momentum)
        world.apply_command('r0', agent.tick(s, hand_forces_world=forces).command)
        world.step()
    true_w, balance = np.mean(true_w, axis=0), np.mean(balance, axis=0)
    np.testing.assert_allclose(hands[:3], 2 * hand_force, atol=1e-9)       # the load, as the hands receive it
    np.testing.assert_allclose(true_w, balance, atol=0.01)
    known = agent.load_disturbance(forces, 0.0)
    np.testing.assert_allclose(true_w, known, atol=0.1 * np.linalg.norm(known))
    assert true_w[0] > 0.2                                                # the load pulls forward


def test_short_inprocess_carry_reports_each_agents_tracking_and_draws_the_observer(tmp_path):
    from coop_sim.inprocess import run_inprocess
    from coop_sim.plots import run_figures
    from coop_sim.scenario import load_scenario

    scenario = load_scenario('s1')
    run_inprocess(scenario, 3.0, out=tmp_path)
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert set(m['agents']) == {'leader', 'follower'}
    for agent, entry in m['agents'].items():
        assert entry['mpc_state'] == AgentParams().mpc_state
        values = [*entry['com_acc_slope'].values(), *entry['com_acc_r2'].values(), entry['zmp_tracking_rmse_m'],
                  *entry['observer_w_rmse_ratio'].values()]
        assert all(v is not None and math.isfinite(v) for v in values), (agent, entry)
        assert 0.0 < entry['zmp_tracking_rmse_m'] < 0.2
    series = np.load(tmp_path / 'timeseries.npz')
    for agent in ('leader', 'follower'):
        assert series[f'true_w_{agent}'].shape == (len(series['t']), 2)
        assert series[f'zmp_contact_{agent}'].shape == (len(series['t']), 2)
        assert series[f'commanded_{agent}'].shape[1] == 7
    status = run_figures(tmp_path, scenario, snapshots=False)
    assert status['observer.png'] == 'ok', status
    assert (tmp_path / 'observer.png').stat().st_size > 10_000
