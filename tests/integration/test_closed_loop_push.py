"""Lateral pushes on one G1 walking alone at 0.1 m/s, the IS-MPC closed on the observer (AgentParams.mpc_state =
'observer'), in MuJoCo: where the measured state leaves the IS-MPC's feasible set (fixed footsteps), it starts from
the reference state moved part of the way (AgentParams.feasibility_blend) and the WBC's CoM feedback does the rest;
without that the QP is infeasible tick after tick and the robot falls. With the blend off, footstep adaptation
(MpcParams.footstep_adaptation_m) catches a smaller push the fixed footsteps cannot take. Carrying (s1, a robot
leader, every robot closed on the observer): a 54 N push on the follower is survived with w_hat and fells it with
w = 0 planned, and another is survived with the landing retimed (AgentParams.support_end_shifts_s) and fells it on
the planned timing. Walking alone, the blend off also turns the retiming off, so that what the footsteps do shows."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from coop_control.agent import Agent, AgentParams
from coop_control.footstep import GaitParams
from coop_control.ismpc import MpcParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_sim.inprocess import run_inprocess
from coop_sim.scenario import FaultSpec, load_scenario
from coop_sim.world import RobotPlacement, World

PUSH_T_S, PUSH_DURATION_S, END_S = 4.0, 0.2, 6.5
NO_BLEND = {'feasibility_blend': (), 'relaxed_stability_weight': 0.0, 'support_end_shifts_s': ()}


def _pushed_walk(force_y_n: float, mpc_params: MpcParams | None = None, **agent_params) -> dict:
    """A forward walk pushed sideways at the torso: whether it fell, the feasibility fraction of every walking tick,
    the MPC failures and the largest footstep shift the MPC made (m)."""
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait),
                  AgentParams(mpc_state='observer', **agent_params), mpc_params=mpc_params)
    torso = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, f'r0/{robot.torso_frame}')
    z0 = float(robot.q_standing[2])
    run = {'fell': False, 'feasibility': [], 'failures': 0, 'largest_shift_m': 0.0}
    for _ in range(int(round(END_S / world.control_period_s))):
        s = world.state('r0')
        if agent.plan is None and s.t_s >= 0.5 - 1e-9:
            agent.start_walking(s.t_s)
        on = PUSH_T_S <= s.t_s + 1e-9 < PUSH_T_S + PUSH_DURATION_S
        world.data.xfrc_applied[torso, :3] = (0.0, force_y_n, 0.0) if on else 0.0
        out = agent.tick(s, planner_args=(np.array([0.1, 0.0, 0.0]),))
        world.apply_command('r0', out.command)
        world.step()
        if agent.plan is not None:
            run['feasibility'].append(out.mpc_feasibility)
            run['failures'] += not out.mpc_ok
            run['largest_shift_m'] = max(run['largest_shift_m'], float(np.linalg.norm(out.footstep_shift_xy)))
        if s.base_position_m[2] / z0 < 0.7:
            run['fell'] = True
            break
    return run


@pytest.mark.parametrize('force_y_n', [40.0, pytest.param(-40.0, marks=pytest.mark.slow)])   # -40: 14 s
def test_the_closed_loop_catches_a_40_n_push_walking(force_y_n):
    run = _pushed_walk(force_y_n)
    assert not run['fell']
    assert run['failures'] == 0
    assert min(run['feasibility']) < 1.0         # the measured state did leave the feasible set
    assert run['feasibility'][-1] == 1.0         # ... and the MPC starts from it again once recovered


def test_without_the_feasibility_blend_the_same_push_fells_it():
    run = _pushed_walk(40.0, **NO_BLEND)
    assert run['fell']
    assert run['failures'] > 10


@pytest.mark.parametrize('adaptation_m, survives', [((0.0, 0.0), False), ((0.1, 0.1), True)])
def test_with_the_blend_off_moving_the_next_footsteps_catches_a_push_the_fixed_ones_cannot(adaptation_m, survives):
    # measured: fixed footsteps survive 7 N towards -y and fall at 8-15 N; adapted they survive 8 N and fall at 10
    run = _pushed_walk(-8.0, MpcParams(footstep_adaptation_m=adaptation_m), **NO_BLEND)
    assert run['fell'] != survives
    if survives:
        assert run['largest_shift_m'] > 0.01     # it was the footsteps that moved


def test_the_observer_s_w_hat_is_what_catches_a_56_n_push_walking():
    """The same closed loop planning against w = 0 (AgentParams.observer_w_in_mpc False) falls under a push that it
    survives with w_hat in the stability constraint: the test fails if the disturbance estimate stops mattering.
    Measured: with w_hat it survives 44-60 N towards -y and 48-60 N towards +y; with w = 0 it falls at 44 and
    52-60 N towards -y (48 N survived) and at 48-60 N towards +y."""
    assert not _pushed_walk(-56.0)['fell']
    assert _pushed_walk(-56.0, observer_w_in_mpc=False)['fell']


def _pushed_carry(force_y_n: float, **agent_params) -> dict:
    """s1 with a robot leader, every robot closed on the observer (``agent_params`` replaced in every agent's
    AgentParams); the follower's torso pushed sideways for 0.2 s at 3 s (walking since 1.1 s), 3 s more: the
    metrics."""
    push = FaultSpec('push', 3.0, 'follower', PUSH_DURATION_S, (0.0, force_y_n, 0.0))
    scenario = dataclasses.replace(load_scenario('s1'), faults=(push,), duration_s=6.0)

    def configure(roles):
        for role in roles.values():
            role.agent.set_mpc_state('observer')
            role.agent.p = dataclasses.replace(role.agent.p, **agent_params)

    return run_inprocess(scenario, configure=configure)


def _survived(metrics: dict) -> None:
    assert metrics['completed'], metrics['end_reason']
    assert metrics['hands_opened_s'] == {}              # a survived push opens no hand
    assert {a: m['mpc_state'] for a, m in metrics['agents'].items()} == {'leader': 'observer', 'follower': 'observer'}


def test_carrying_the_observer_s_w_hat_catches_a_54_n_push_that_fells_the_follower_without_it():
    """Measured (towards -y at 3 s): with w_hat the follower survives 42-54 N and 62 N with no hand opened (falls at
    58 N); with w = 0 planned it survives 42-46 N and 52 N and falls at 50 N and 54-62 N. 54 N: inside that window."""
    _survived(_pushed_carry(-54.0))
    without = _pushed_carry(-54.0, observer_w_in_mpc=False)
    assert without['fallen']['follower'], without['end_reason']


def test_carrying_a_retimed_landing_catches_a_50_n_push_that_fells_the_follower_on_the_planned_timing():
    """Measured (towards +y at 3 s): with the support's end moved where the IS-MPC needs it
    (AgentParams.support_end_shifts_s) the follower survives 42-58 N with no hand opened; on the planned timing it
    survived 40-46 N and fell at 48-54 N (both ranges measured with the observer on the CoM position only)."""
    _survived(_pushed_carry(50.0))
    fixed = _pushed_carry(50.0, support_end_shifts_s=())
    assert fixed['fallen']['follower'], fixed['end_reason']
