"""The grasp guard tells a push from a partner going down, with every robot's IS-MPC closed on the observer
(mpc_state 'observer'), in one process on the real world, roles and solvers: s1 pushed sideways at 6 s.

A survived push rolls the object in the hands (15 N between the hands' vertical deviations for 0.14-0.2 s) but does
not drag them along their line; a toppling partner does both (test_faults: leader crashes)."""

from __future__ import annotations

import dataclasses

import pytest

from coop_control.grasp_guard import GraspGuardParams
from coop_sim.inprocess import run_inprocess
from coop_sim.scenario import FaultSpec, load_scenario

PUSH_T_S, PUSH_S, END_S = 6.0, 0.2, 8.5


def _pushed_s1(agent: str, force_y_n: float, guard: GraspGuardParams | None = None) -> dict:
    push = FaultSpec('push', PUSH_T_S, agent, PUSH_S, (0.0, force_y_n, 0.0))
    scenario = dataclasses.replace(load_scenario('s1'), faults=(push,), duration_s=END_S)

    def configure(roles):
        for role in roles.values():
            if guard is not None:
                role.grasp_guard.params = guard

    return run_inprocess(scenario, configure=configure, mpc_state='observer')


@pytest.mark.slow
@pytest.mark.parametrize('agent, force_y_n', [('follower', -40.0), ('leader', 40.0)])
def test_a_survived_40_n_push_on_either_robot_opens_no_hand(agent, force_y_n):
    m = _pushed_s1(agent, force_y_n)
    assert m['completed'], m['end_reason']
    assert not any(m['fallen'].values()) and m['hands_opened_s'] == {}
    assert {a['mpc_state'] for a in m['agents'].values()} == {'observer'}


@pytest.mark.slow
def test_counting_the_roll_without_the_drag_reads_the_same_push_as_a_crash():
    # measured: a 56 N push on the follower towards -y is survived with no hand opened by the default guard, and
    # counting the roll alone opens hands; at 40 and 48 N neither guard opens
    survived = _pushed_s1('follower', -56.0)
    assert not any(survived['fallen'].values()) and survived['hands_opened_s'] == {}
    m = _pushed_s1('follower', -56.0, GraspGuardParams(release_roll_drag_n=0.0))
    assert m['hands_opened_s'], m['end_reason']
