"""Impaired links (coop_sim.network): each kind in a short run on the real world, roles and solvers, and the
link's rules on its own (what is late, lost, stale, held)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coop_sim.episode_loop import AgentCommand
from coop_sim.inprocess import run_inprocess
from coop_sim.network import LinkOption, Network, scenario_with_links
from coop_sim.scenario import ScenarioError, load_scenario, parse_scenario

PERIOD_NS = 10_000_000
STEP_S = 0.002


def _s1(*faults: dict, duration: float = 4.0):
    import yaml

    s1 = load_scenario('s1')
    data = yaml.safe_load(open(s1.source))
    data['faults'] = list(faults)
    data['duration'] = duration
    return parse_scenario(data, s1.source)


def _link(kind: str, **keys) -> dict:
    base = {'kind': kind, 't': 0.5, 'agent': 'follower', 'duration': 10.0}
    if kind != 'partition':
        base['direction'] = 'both'
    return {**base, **keys}


def test_link_faults_are_validated_and_errors_name_the_key():
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.jitter'):
        _s1(_link('link_delay', latency=0.002))
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.jitter'):
        _s1(_link('link_delay', latency=0.002, jitter=0.003))         # would arrive before it left
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.loss'):
        _s1(_link('link_loss', loss=1.5))
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.direction'):
        _s1(_link('link_loss', loss=0.1, direction='uplink'))
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        _s1(_link('partition', agent='follower_3'))
    with pytest.raises(ValueError, match='LOSS_PCT'):
        LinkOption.parse('follower:5:1:x')
    with pytest.raises(ScenarioError, match=r'faults\[0\]\.agent'):
        scenario_with_links(load_scenario('s1'), [LinkOption.parse('follwer:5')])


def _commands(network: Network, k: int, answers: dict[str, int]):
    command = AgentCommand(servo=None)
    network.commands_sent(k, k * PERIOD_NS, {a: dataclasses.replace(command, stamp_ns=s) for a, s in answers.items()})
    return network.arrivals(k * PERIOD_NS, 5)


def test_the_link_delays_each_message_and_applies_it_at_the_physics_step_it_arrives():
    scenario = _s1(_link('link_delay', t=0.0, latency=0.003, jitter=0.0))
    net = Network(scenario, ('leader', 'follower'), 0.01, STEP_S)
    sensors = {a: object() for a in ('leader', 'follower')}
    got = net.deliver(0, 0, sensors)                            # tick 0 passes unimpaired
    assert set(got) == {'leader', 'follower'}
    _commands(net, 0, {'leader': 0, 'follower': 0})
    got = net.deliver(1, PERIOD_NS, sensors)
    arrivals, hold = _commands(net, 1, {a: PERIOD_NS for a in got})
    # the follower's bundle arrives 3 ms into the period, its answer 3 ms later: physics step 3 of 5 (6 ms)
    assert sorted((step, agent) for step, agent, _ in arrivals) == [(0, 'leader'), (3, 'follower')]
    assert hold == []


def test_a_late_sensor_message_is_never_used_twice_nor_after_a_newer_one_and_a_silent_agent_is_held():
    scenario = _s1(_link('link_delay', t=0.0, latency=0.012, jitter=0.0))     # more than a period
    net = Network(scenario, ('follower',), 0.01, STEP_S)
    data = {k: type('S', (), {'t_s': k * 0.01})() for k in range(8)}
    used = []
    for k in range(8):
        got = net.deliver(k, k * PERIOD_NS, {'follower': data[k]})
        if 'follower' in got:
            used.append(round(got['follower'].t_s / 0.01))
            arrivals, hold = _commands(net, k, {'follower': k * PERIOD_NS})
        else:
            arrivals, hold = _commands(net, k, {})
    c = net.counts['follower']
    # period 1 brings nothing (bundle 1 arrives at 22 ms): period 2 starts with a tick on the held inputs at 10 ms,
    # then bundle 1 (stamped as that tick) brings what it went without; from then on one arrives in each period
    assert used == [0, 1, 2, 3, 4, 5, 6]
    assert (c['sensor_periods_missed'], c['held_ticks'], c['sensors_stale']) == (1, 1, 0)
    assert c['commands_late'] == 5          # each answer 24 ms after its stamp (bundle 6's after the last period)

    # bundle 1 delayed 25 ms, bundle 3 15 ms, the others not: 1 arrives after 2 was used, 3 with 4 in one period
    late = Network(_s1(_link('link_delay', t=0.01, duration=0.005, latency=0.025, jitter=0.0),
                       _link('link_delay', t=0.03, duration=0.005, latency=0.015, jitter=0.0)),
                   ('follower',), 0.01, STEP_S)
    used = []
    for k in range(8):
        got = late.deliver(k, k * PERIOD_NS, {'follower': data[k]})
        used += [round(got['follower'].t_s / 0.01)] if got else []
        _commands(late, k, {'follower': k * PERIOD_NS} if got else {})
    c = late.counts['follower']
    assert used == [0, 2, 4, 5, 6, 7] and c['sensors_stale'] == 2, (used, c)

    # a partition: nothing arrives; after one held period the servo hold takes over
    part = Network(_s1(_link('partition', t=0.0)), ('follower',), 0.01, STEP_S)
    holds = []
    for k in range(6):
        got = part.deliver(k, k * PERIOD_NS, {'follower': data[k]})
        answers = {'follower': k * PERIOD_NS} if got else {}
        if k > 0 and 'follower' in part.held_now:
            answers = {'follower': part.held_now['follower']}
        arrivals, hold = _commands(part, k, answers)
        holds += [(k, a) for a in hold]
    c = part.counts['follower']
    # tick 0 passes; period 1 keeps tick 0's command (held), the servo hold takes over from period 2; the agent's
    # held ticks (from period 2, after the empty period 1) are lost on the way back
    assert c['sensors_lost'] == 5 and c['held_ticks'] == 4 and c['commands_lost'] == 4
    assert c['command_held_periods'] == 1 and holds == [(2, 'follower')] and c['servo_hold_periods'] == 4


def test_loss_draws_depend_on_the_seed_agent_and_stamp_only():
    scenario = _s1(_link('link_loss', t=0.0, loss=0.3))
    a, b = (Network(scenario, ('leader', 'follower'), 0.01, STEP_S) for _ in range(2))
    fates_a = [a.links['follower'].fate('sensors', k * PERIOD_NS, k * PERIOD_NS).lost for k in range(1, 400)]
    fates_b = [b.links['follower'].fate('sensors', k * PERIOD_NS, k * PERIOD_NS).lost for k in reversed(range(1, 400))]
    assert fates_a == fates_b[::-1]
    assert 0.2 < np.mean(fates_a) < 0.4
    assert not any(a.links['leader'].fate('sensors', k * PERIOD_NS, k * PERIOD_NS).lost for k in range(1, 100))


@pytest.mark.parametrize('kind, keys, counters', [
    ('link_delay', {'latency': 0.006, 'jitter': 0.002}, ('commands_late', 'command_held_periods')),
    ('link_loss', {'loss': 0.01}, ('sensors_lost', 'commands_lost', 'held_ticks')),
    ('partition', {'t': 2.0, 'duration': 0.3}, ('sensors_lost', 'commands_lost', 'held_ticks',
                                                 'servo_hold_periods')),
])
def test_each_impairment_shows_in_the_counters(kind, keys, counters):
    m = run_inprocess(_s1(_link(kind, **keys), duration=4.0))
    follower, leader = m['network']['follower'], m['network']['leader']
    for name in counters:
        assert follower[name] > 0, (name, follower)
    assert not any(v for k, v in leader.items() if not k.endswith('_sent')), leader     # the leader's link is clean
    if kind == 'partition':
        assert follower['sensors_lost'] == 30 and follower['commands_lost'] >= 29, follower
    if kind != 'partition':            # a partition of 0.3 s while carrying may end the run; the others must not
        assert m['completed'], m['end_reason']


@pytest.mark.slow
def test_s1_completes_with_the_followers_link_at_5_ms_and_1_percent_loss():
    """The issue's bar: the whole s1 (30 s) with the follower's link at 5 ms +-1 ms one way and 1 % loss."""
    scenario = scenario_with_links(load_scenario('s1'), [LinkOption.parse('follower:5:1:1')])
    m = run_inprocess(scenario)
    assert m['completed'] and m['grasp_kept'], m['end_reason']
    follower = m['network']['follower']
    assert follower['sensors_lost'] > 10 and follower['commands_lost'] > 10 and follower['commands_late'] > 1000
    assert m['follower_velocity_rmse_mps'] < 0.02
