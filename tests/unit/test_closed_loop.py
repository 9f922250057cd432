"""Closed-loop IS-MPC modes of the agent (AgentParams.mpc_state): parameters (walks: test_closed_loop_walk)."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.agent import MPC_STATES, AgentParams, wbc_params_for
from coop_control.footstep import FootstepPlan
from coop_control.ismpc import MpcState
from coop_control.params import ParameterError
from coop_control.wbc import WbcParams


def test_modes_validate():
    for mode in MPC_STATES:
        AgentParams(mpc_state=mode)
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='bogus')
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='blend', mpc_feedback_gain=0.0)
    with pytest.raises(ParameterError, match='observer_zmp'):
        AgentParams(observer_zmp='contact')
    with pytest.raises(ParameterError, match='feasibility_blend'):
        AgentParams(feasibility_blend=(0.5, 1.0))
    with pytest.raises(ParameterError, match='relaxed_stability_weight'):
        AgentParams(relaxed_stability_weight=-1.0)


def test_the_observer_reads_the_measured_zmp_by_default():
    assert AgentParams().observer_zmp == 'measured'


def test_closed_loops_get_the_weights_that_realise_the_plan():
    assert wbc_params_for('reference') == WbcParams()
    for mode in ('observer', 'measured', 'blend'):
        assert wbc_params_for(mode) == WbcParams.lip_tracking()


def test_closed_loops_retry_in_a_longer_box_along_the_sole_within_the_ankle_s_reach():
    from coop_control.agent import Agent
    from coop_control.robot_model import load_robot

    robot = load_robot('g1')
    load_n = -7.5 * 9.81                    # the heaviest share of the Monte Carlo envelope, on both hands
    open_loop = Agent(robot, params=AgentParams(mpc_state='reference', vertical_hand_force_n=load_n))
    assert open_loop.mpc.params.zmp_box_x_m == pytest.approx(0.07)          # the paper's d_z,x
    assert open_loop._long_box_mpc is None
    closed = Agent(robot, params=AgentParams(mpc_state='observer', vertical_hand_force_n=load_n))
    assert closed.mpc.params.zmp_box_x_m == pytest.approx(0.07)             # tried first, as in the open loop
    box = closed._long_box_mpc.params
    assert box.zmp_box_x_m == pytest.approx(AgentParams().closed_loop_zmp_box_x_m) and box.zmp_box_x_m > 0.07
    assert box.zmp_box_y_m == pytest.approx(0.07) and box.zmp_offset_x_m == closed.mpc.params.zmp_offset_x_m
    # the box, centred where the ankle pitch limit allows, stays inside the CoP range that limit leaves
    reach_m = min(robot.effort_limit_nm[i] for i, n in enumerate(robot.joint_names) if 'ankle_pitch' in n) / (
        robot.mass_kg * 9.81 - load_n)
    ankle_x_m = -float(robot.sole_from_ankle_m[0])
    assert ankle_x_m - reach_m < box.zmp_offset_x_m - box.zmp_box_x_m / 2
    assert box.zmp_offset_x_m + box.zmp_box_x_m / 2 < ankle_x_m + reach_m
    # switching the loop switches the retry
    open_loop.set_mpc_state('observer')
    assert open_loop._long_box_mpc.params.zmp_box_x_m == pytest.approx(box.zmp_box_x_m)
    closed.set_mpc_state('reference')
    assert closed._long_box_mpc is None
    with pytest.raises(ParameterError, match='closed_loop_zmp_box_x_m'):
        AgentParams(closed_loop_zmp_box_x_m=0.0)


def _too_fast_forward(agent) -> tuple[float, FootstepPlan, np.ndarray]:
    """A single-support tick of a LIP walk with the CoM 0.16 m/s faster forward than planned: (t, plan, measured
    (3, 2) state)."""
    from lip_walks import plan_at, walked_state, walking_steps

    from coop_control.ismpc import IsMpc

    steps, previous = walking_steps()
    t_s = 1.95                                         # single support, the landing 0.25 s ahead
    walked = walked_state(steps, previous, t_s, IsMpc(agent.mpc.params, agent.gait, agent.eta))
    measured = np.stack([walked.com_xy, walked.com_velocity_xy, walked.zmp_xy])
    measured[1, 0] += 0.16
    return t_s, plan_at(steps, previous, t_s), measured


@pytest.mark.parametrize('retry_box_x_m, retried', [(0.10, True), (0.07, False)])
def test_a_state_the_7_cm_box_cannot_take_is_planned_from_in_the_10_cm_box(retry_box_x_m, retried):
    """Walking, the CoM 0.16 m/s faster forward than the plan: from that state no ZMP in the paper's 7 cm box meets
    the stability constraint (nor from the partial blends towards a reference that is the same state), the 10 cm
    box's does: the closed loop plans from the measured state in it. Without the retry box (and without retiming)
    the MPC goes on to the soft stability constraint."""
    from coop_control.agent import Agent
    from coop_control.robot_model import load_robot

    agent = Agent(load_robot('g1'), params=AgentParams(mpc_state='observer', closed_loop_zmp_box_x_m=retry_box_x_m,
                                                       support_end_shifts_s=()))
    t_s, plan, measured = _too_fast_forward(agent)
    gen = agent._generate_com(t_s, measured.copy(), plan, np.zeros(2), measured.copy())
    if retried:
        assert gen.mpc_ok and not gen.relaxed and gen.feasibility == 1.0
        np.testing.assert_array_equal(gen.start, measured)
    else:
        assert gen.relaxed


def test_a_state_the_planned_landing_time_cannot_take_is_planned_from_with_the_support_retimed():
    """The same too-fast state, the 7 cm box only: the IS-MPC cannot start from it with the landing 0.25 s ahead, but
    can with the landing moved by one of ``support_end_shifts_s``: the agent keeps that plan (``steps[1]`` lands that
    much later or sooner, every later step keeps its length) and plans from the measured state in it."""
    from coop_control.agent import Agent
    from coop_control.robot_model import load_robot

    params = AgentParams(mpc_state='observer', closed_loop_zmp_box_x_m=0.07)
    agent = Agent(load_robot('g1'), params=params)
    t_s, plan, measured = _too_fast_forward(agent)
    assert not agent.mpc.step(t_s, MpcState(*measured.copy()), plan, np.zeros(2)).ok
    gen = agent._generate_com(t_s, measured.copy(), plan, np.zeros(2), measured.copy())
    assert gen.mpc_ok and not gen.relaxed and gen.feasibility == 1.0
    np.testing.assert_array_equal(gen.start, measured)
    shift = gen.support_end_shift_s
    assert shift in params.support_end_shifts_s
    assert agent.support_retimings == 1
    kept = agent.plan
    assert kept.steps[0].duration_s == pytest.approx(plan.steps[0].duration_s + shift)
    for was, now in zip(plan.steps[1:], kept.steps[1:], strict=True):
        assert now.t_start_s == pytest.approx(was.t_start_s + shift)
        assert now.duration_s == was.duration_s and now.position.tolist() == was.position.tolist()
    assert kept.steps[1].t_start_s >= t_s + params.retime_min_swing_left_s
    with pytest.raises(ParameterError, match='support_end_shifts_s'):
        AgentParams(support_end_shifts_s=(0.1, 0.0))


def test_held_measurements_neither_move_the_observer_nor_the_closed_loop_s_start():
    """A dropped stream repeats its last values: the closed loop starts from its own reference state against the w
    it was planned with, and its observer keeps its estimate; the next fresh measurement updates it. Before the
    observer has had a finite ZMP, the MPC starts from the measured CoM state."""
    from types import SimpleNamespace

    from coop_control.agent import Agent
    from coop_control.robot_model import load_robot

    agent = Agent(load_robot('g1'), params=AgentParams(mpc_state='observer'))
    t_s, plan, measured = _too_fast_forward(agent)

    def measurement(com_xy, zmp_xy):
        return SimpleNamespace(com_m=np.array([*com_xy, 0.7]), com_velocity_mps=np.array([*measured[1], 0.0]),
                               zmp_xy=np.asarray(zmp_xy, dtype=float), sole_sensors=True)

    reference = measured.copy()
    reference[:2] += 0.05                              # the reference state apart from what is measured
    agent._mpc_state, agent._mpc_w = reference.copy(), np.array([0.1, -0.2])
    start, _ = agent._mpc_start_state(t_s, t_s - 0.01, measurement(measured[0], [np.nan, np.nan]), plan, None)
    assert agent.observer.state is None
    np.testing.assert_array_equal(start[:2], measured[:2])
    agent._mpc_start_state(t_s, t_s - 0.01, measurement(measured[0], measured[2]), plan, None)
    estimate = agent.observer.state
    moved = measurement(measured[0] + 0.02, measured[2])
    start, w_hat = agent._mpc_start_state(t_s + 0.01, t_s, moved, plan, None, held=True)
    np.testing.assert_array_equal(agent.observer.state, estimate)
    np.testing.assert_array_equal(start, reference)
    np.testing.assert_array_equal(w_hat, [0.1, -0.2])
    agent._mpc_start_state(t_s + 0.01, t_s, moved, plan, None)
    assert not np.array_equal(agent.observer.state, estimate)
