"""The heaviest-table trial: the nominal table is carried, a far too heavy one fells a robot, and the trial names
the joint most often at a limit when it does."""

from __future__ import annotations

from coop_sim.heaviest_table import trial


def test_nominal_table_is_carried_and_a_far_too_heavy_one_ends_at_a_named_joint_limit():
    light = trial('s1', 10.0, 'reference', 1.5)
    assert light['survived'], light
    heavy = trial('s1', 25.0, 'reference', 6.0)
    assert not heavy['survived'], heavy
    assert heavy['end_reason'] != 'completed'
    assert heavy['limiting_joint'] is not None, heavy
    agent, rest = heavy['limiting_joint'].split('/')
    assert agent in ('leader', 'follower') and rest.endswith(('(effort)', '(position)')), heavy['limiting_joint']
    assert 0.0 < max(heavy['at_limit_final_window'].values()) <= 1.0
