"""Faults injected from the scenario, run in one process on the real world, roles and solvers.

The human leader (compliant hands) keeps these runs about the follower alone; each run is short.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coop_control.agent import AgentParams, wbc_params_for
from coop_control.follower_feel import FollowerFeelParams
from coop_sim.inprocess import inprocess_loop, run_inprocess
from coop_sim.metrics import landing_steps_m
from coop_sim.scenario import ScenarioError, parse_scenario

FAULT_T = 2.0
HALF_TICK = 0.005        # the logged times are MuJoCo's summed steps: compare with half a tick of margin


def _scenario(*faults: dict, leader: str = 'human', duration: float = 4.0):
    return parse_scenario({
        'name': 'fault', 'duration': duration, 'object': {'kind': 'table', 'mass': 10.0},
        'leader': {'kind': leader, 'velocity_profile': [[0.0, 0.0, 0.0, 0.0], [1.0, 0.05, 0.0, 0.0]]},
        'faults': list(faults),
    })


def _run(scenario, configure=None, mpc_state: str | None = None) -> tuple[dict, np.ndarray]:
    rows = []

    def on_tick(world, outputs):
        o = outputs.get('follower')
        rows.append((world.time_s, o is not None, o is not None and o.holding, o is not None and o.stepping,
                     o.rejected_inputs if o is not None else -1, o.solver_failures if o is not None else -1,
                     o.support_foot if o is not None else -1))

    metrics = run_inprocess(scenario, configure=configure, on_tick=on_tick, mpc_state=mpc_state)
    return metrics, np.array(rows, dtype=float)


def test_fault_entries_are_validated_and_errors_name_the_key():
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.force'):
        _scenario({'t': 1.0, 'kind': 'push', 'agent': 'follower', 'duration': 0.2})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.kind'):
        _scenario({'t': 1.0, 'kind': 'meteor'})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        _scenario({'t': 1.0, 'kind': 'wrench_nan', 'agent': 'leader', 'duration': 0.2})   # no leader robot
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.kind'):
        _scenario({'t': 1.0, 'kind': 'leader_crash'})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.speed'):
        _scenario({'t': 1.0, 'kind': 'object_mass', 'mass': 12.0, 'speed': 1})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.share'):
        _scenario({'t': 1.0, 'kind': 'human_load'})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.share'):
        _scenario({'t': 1.0, 'kind': 'human_load', 'share': 1.5})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.kind'):
        _scenario({'t': 1.0, 'kind': 'human_load', 'share': 0.5}, leader='robot')      # no human to let go
    assert _scenario({'t': 1.0, 'kind': 'human_load', 'share': 0.5}).faults[0].share == 0.5


def test_nan_wrenches_are_rejected_counted_and_the_follower_holds_then_walks_again():
    m, r = _run(_scenario({'t': FAULT_T, 'kind': 'wrench_nan', 'agent': 'follower', 'duration': 0.2}))
    assert m['completed'], m['end_reason']
    t, holding, stepping, rejected = r[:, 0], r[:, 2] > 0, r[:, 3] > 0, r[:, 4]
    before = (t > 1.5) & (t < FAULT_T - HALF_TICK)
    during = (t > FAULT_T - HALF_TICK) & (t < FAULT_T + 0.2 - HALF_TICK)
    assert stepping[before].all() and not holding[before].any()
    # both wrist channels rejected at each of the fault's 20 ticks, nothing after it
    assert rejected[during][-1] - rejected[before][-1] == 2 * 20
    assert rejected[-1] == rejected[during][-1]
    # stale once no good wrench came for 100 ms: hold from then on, for as long as the fault lasts
    first_hold = t[holding & (t > 1.0)][0]
    assert FAULT_T + 0.09 <= first_hold <= FAULT_T + 0.12
    assert holding[(t > first_hold) & (t < FAULT_T + 0.2 - HALF_TICK)].all()
    # good data again: stepping resumes after the resume delay (0.3 s) and the next double support
    assert stepping[t > FAULT_T + 1.2].all()


def test_a_dropped_sensor_stream_makes_the_follower_tick_on_held_values_and_hold():
    m, r = _run(_scenario({'t': FAULT_T, 'kind': 'sensor_dropout', 'agent': 'follower', 'duration': 0.2}))
    assert m['completed'], m['end_reason']
    t, ticked, holding, stepping = r[:, 0], r[:, 1] > 0, r[:, 2] > 0, r[:, 3] > 0
    gap = (t > FAULT_T - HALF_TICK) & (t < FAULT_T + 0.2 - HALF_TICK)
    # no command for the first 100 ms (servos hold the last one), then held ticks that hold balance
    assert not ticked[gap & (t < FAULT_T + 0.09)].any()
    assert ticked[gap & (t > FAULT_T + 0.12)].all() and holding[gap & (t > FAULT_T + 0.12)].all()
    assert stepping[t > FAULT_T + 1.2].all()


def test_a_dropout_as_a_foot_lands_stands_over_the_feet_as_they_came_down_and_walks_on():
    # the stream drops at 2.35 s, as the right foot lands: on the old values the follower leans onto it and its
    # left foot lifts and comes down 8 cm inwards; closed on the observer, a plan started from the stand point of
    # the old feet (4 cm off the new feet's middle) is out of the IS-MPC's reach, and the soft-constrained plan
    # it runs on instead fells the robot 1.2 s later
    roles = {}
    m, r = _run(_scenario({'t': 2.35, 'kind': 'sensor_dropout', 'agent': 'follower', 'duration': 0.2}),
                configure=roles.update, mpc_state='observer')
    assert m['completed'], m['end_reason']
    assert not m['fallen']['follower']
    assert roles['follower'].agent.restands >= 1
    t, stepping = r[:, 0], r[:, 3] > 0
    assert stepping[(t > 3.1) & (t < 3.6)].all()       # walking again within 0.55 s of the stream's return


@pytest.mark.slow
@pytest.mark.parametrize('mpc_state', ['reference', 'observer'])
def test_a_dropout_at_any_phase_of_a_step_is_survived(mpc_state):
    falls = []
    for fault_t in np.round(np.arange(1.8, 2.6001, 0.05), 2):        # a step is 0.6 s: every 50 ms of one
        m, _ = _run(_scenario({'t': float(fault_t), 'kind': 'sensor_dropout', 'agent': 'follower', 'duration': 0.2}),
                    mpc_state=mpc_state)
        if not m['completed']:
            falls.append((float(fault_t), m['end_reason']))
    assert falls == []


def test_three_solver_failures_in_a_row_stop_the_stepping_and_the_robot_stays_up():
    def failing_mpc(roles):      # real ProxSuite solves (every QP given to it) that cannot converge in one iteration
        a = roles['follower'].agent
        a.set_mpc_params(dataclasses.replace(a.mpc.params, max_iter=1, qp_solver='proxsuite'))

    m, r = _run(_scenario(), configure=failing_mpc)
    assert m['completed'], m['end_reason']
    t, holding, stepping, failures = r[:, 0], r[:, 2] > 0, r[:, 3] > 0, r[:, 5]
    assert failures[-1] >= 3
    first_hold = t[holding & (t > 0.2)][0]
    assert failures[t == first_hold][0] >= 3
    assert not stepping[(t > first_hold) & (t < first_hold + 0.3)].any()
    assert not m['fallen']['follower']


def test_a_lateral_push_on_the_follower_torso_is_survived():
    m, _ = _run(_scenario({'t': FAULT_T, 'kind': 'push', 'agent': 'follower', 'force': [0.0, 40.0, 0.0],
                           'duration': 0.2}))
    assert m['completed'], m['end_reason']
    assert m['hands_opened_s'] == {}         # a push is not the partner going down: the hands hold on


@pytest.mark.parametrize('mpc_state', ['reference', 'observer'])
@pytest.mark.parametrize('leader', ['human', 'robot'])
def test_a_6_kg_load_put_on_the_table_at_once_is_carried_on(leader, mpc_state):
    # 10 -> 16 kg: each hand's share grows by 15 N over the weighed rest force, 20-24 N as the load lands; the
    # grasp guards judge a pull without the vertical load both hands share, and keep holding. Closed on the
    # observer, the hands' whole-body weight (WbcParams.lip_tracking: 20) is what carries it: at 10 the follower's
    # guard let go 1.5 s after the load landed (both robots' with a robot leader, 2.7-3.0 s after)
    m, _ = _run(_scenario({'t': FAULT_T, 'kind': 'object_mass', 'mass': 16.0}, leader=leader, duration=5.0),
                mpc_state=mpc_state)
    assert m['completed'], m['end_reason']
    assert m['grasp_kept'] and m['hands_opened_s'] == {}
    assert not any(m['fallen'].values())


@pytest.mark.parametrize('crash_t', [2.0, 2.2, 2.6, 4.0])      # crashes at different phases of the gait
def test_after_a_leader_crash_the_follower_lets_go_stops_within_2_s_and_stays_up(crash_t):
    # the crashed leader's drives hold its joints mid-step: it topples about 1.3 s later and would drag the
    # follower down through the grasp; the follower feels the object roll in its hands, lets go and stands
    m, r = _run(_scenario({'t': crash_t, 'kind': 'leader_crash'}, leader='robot', duration=crash_t + 4.0))
    assert m['completed'], m['end_reason']
    assert not m['fallen']['follower'] and m['fallen']['leader']
    opened = m['hands_opened_s']['follower']
    assert crash_t < opened < crash_t + 2.0
    t, holding, support = r[:, 0], r[:, 2] > 0, r[:, 6]
    assert holding[t > opened + HALF_TICK].all()          # and it stays put: no stepping after letting go
    assert (support[t > crash_t + 2.0] == 2).all()        # both feet down within 2 s of the crash, ever after


def test_a_crashed_leader_that_stays_standing_is_held_on_to():
    # crashed at 2.3 s, the closed loop's leader is frozen where its drives hold it standing: nothing topples, the
    # object does not roll, and the follower's guard has nothing to let go for
    m, _ = _run(_scenario({'t': 2.3, 'kind': 'leader_crash'}, leader='robot', duration=6.3))
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower': False}
    assert m['hands_opened_s'] == {} and m['grasp_kept']


def test_a_hold_stops_at_the_walking_weight_letting_go_stands_at_least_as_stiff():
    roles, weights = {}, []

    def on_tick(world, outputs):
        o = outputs.get('follower')
        if o is not None:
            weights.append((world.time_s, o.holding, roles['follower'].agent.wbc.p.w_com))

    scenario = _scenario({'t': FAULT_T, 'kind': 'wrench_nan', 'agent': 'follower', 'duration': 0.2})
    m = run_inprocess(scenario, configure=roles.update, on_tick=on_tick)
    assert m['completed'], m['end_reason']
    w = np.array(weights, dtype=float)
    walking_weight = wbc_params_for(AgentParams().mpc_state).w_com
    assert w[:, 1].any() and (w[:, 2] == walking_weight).all()   # a NaN hold stops and resumes at the walking weight
    assert roles['follower'].params.let_go_com_weight == 1000.0


@pytest.mark.parametrize('let_go_com_weight, falls', [(None, False), (100.0, True)])
def test_open_loop_after_letting_go_the_follower_falls_after_a_crash_at_2_6_s_without_the_stiffer_weight(
        let_go_com_weight, falls):
    """The open loop walks at w_com 100, too soft to stop a sway it lets go in; the closed loop's lip-tracking
    weight is stiffer than the let-go weight (the crash tests above run in it)."""
    def configure(roles):
        role = roles['follower']
        if let_go_com_weight is not None:
            role.params = dataclasses.replace(role.params, let_go_com_weight=let_go_com_weight)

    m, _ = _run(_scenario({'t': 2.6, 'kind': 'leader_crash'}, leader='robot', duration=6.6), configure=configure,
                mpc_state='reference')
    assert m['fallen']['follower'] == falls     # the sway it stopped in carries its CoM over the right foot


def test_follower_fault_entries_name_a_follower_and_errors_name_the_key():
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.duration'):
        _scenario({'t': 1.0, 'kind': 'follower_blocked', 'agent': 'follower'})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        _scenario({'t': 1.0, 'kind': 'follower_crash'})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        _scenario({'t': 1.0, 'kind': 'follower_crash', 'agent': 'leader'}, leader='robot')
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        _scenario({'t': 1.0, 'kind': 'follower_blocked', 'agent': 'follower_2', 'duration': 1.0})
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.duration'):
        _scenario({'t': 1.0, 'kind': 'follower_blocked', 'agent': 'follower', 'duration': -1.0})
    with pytest.raises(ScenarioError, match=r'leader\.feel\.stop_at_n'):
        parse_scenario({'name': 'x', 'duration': 1.0, 'leader': {'velocity_profile': [[0.0, 0.0, 0.0, 0.0]],
                                                                  'feel': {'slow_from_n': 9.0, 'stop_at_n': 8.0}}})
    with pytest.raises(ScenarioError, match=r'leader\.feel'):
        parse_scenario({
            'name': 'x', 'duration': 1.0, 'leader': {'kind': 'human', 'velocity_profile': [[0.0, 0.0, 0.0, 0.0]],
                                                     'feel': {'enabled': True}}})


def test_a_blocked_follower_steps_in_place_and_walks_on_when_its_way_is_free():
    """Its footsteps are frozen for the block (each foot lands where it was), its planner afresh afterwards. The run
    ends 0.7 s after the block: behind a human who walked on, its hands stretched, it falls about 1 s after a block
    (a leader that feels it gives way: scripts/leader_feel_compare.sh)."""
    loop = inprocess_loop(_scenario({'t': FAULT_T, 'kind': 'follower_blocked', 'agent': 'follower',
                                     'duration': 1.0}, duration=FAULT_T + 1.7))
    m = loop.run()
    assert m['completed'], m['end_reason']
    assert not m['fallen']['follower'] and m['grasp_kept']
    landed = np.array(loop.episode.landed['follower'])
    during = landing_steps_m(landed, FAULT_T + 0.5, FAULT_T + 1.0)      # after the step in the air landed
    assert during.size >= 1 and (during < 0.01).all(), during
    after = landing_steps_m(landed, FAULT_T + 1.0, FAULT_T + 1.7)
    assert after.size >= 1 and (after > 0.02).any(), after                   # it follows the human again


@pytest.mark.slow
def test_after_a_follower_crash_the_leader_that_feels_it_holds_and_stays_up():
    """The crashed follower's servos hold; the leader feels the object stop giving, holds, and is not dragged over."""
    roles = {}
    scenario = _scenario({'t': 3.0, 'kind': 'follower_crash', 'agent': 'follower'}, leader='robot', duration=6.0)
    scenario = dataclasses.replace(scenario, leader=dataclasses.replace(scenario.leader,
                                                                        feel=FollowerFeelParams(enabled=True)))
    m = run_inprocess(scenario, configure=roles.update)
    assert m['completed'], m['end_reason']          # a crashed follower's fall does not end the run
    assert not m['fallen']['leader']
    assert roles['leader'].feel.holds >= 1
