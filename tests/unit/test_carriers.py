"""Scenario ``carriers:`` lists: placements from the grasps, namespaces, validation errors naming the key."""

from __future__ import annotations

import numpy as np
import pytest

from coop_sim.agent_files import follower_params
from coop_sim.objects import OBJECTS
from coop_sim.scenario import ScenarioError, load_scenario, parse_scenario

PROFILE = {'velocity_profile': [[0.0, 0.05, 0.0, 0.0]]}


def _three(**changes) -> dict:
    data = {'name': 't', 'duration': 5.0, 'object': {'kind': 'long_table', 'mass': 18.0}, 'leader': PROFILE,
            'carriers': [{'role': 'leader', 'grasp': {'edge': 'front'}},
                         {'role': 'follower', 'grasp': {'edge': 'back', 'at': 0.25}},
                         {'role': 'follower', 'grasp': {'edge': 'back', 'at': -0.25}}]}
    data.update(changes)
    return data


def _carriers(*entries) -> dict:
    return _three(carriers=list(entries))


LEADER = {'role': 'leader', 'grasp': {'edge': 'front'}}
BACK = {'role': 'follower', 'grasp': {'edge': 'back'}}


def test_two_carrier_files_keep_their_names_and_places():
    s1 = load_scenario('s1')
    assert s1.carrier_names == ('leader', 'follower') and s1.robot_names == ('leader', 'follower')
    leader, follower = s1.carrier_placements
    assert leader.stance_xy == pytest.approx([0.7, 0.0]) and leader.yaw_rad == pytest.approx(np.pi)
    assert follower.stance_xy == pytest.approx([-0.7, 0.0]) and follower.yaw_rad == 0.0
    assert load_scenario('h1').robot_names == ('follower',)


def test_three_carriers_are_placed_at_their_grasps_and_named_by_order():
    s = parse_scenario(_three())
    assert s.carrier_names == ('leader', 'follower_1', 'follower_2')
    places = {p.name: p for p in s.carrier_placements}
    # the long table's back edge is 1.2 m behind its centre; a G1's hands are 0.2 m ahead of its stance
    assert places['follower_1'].stance_xy == pytest.approx([-1.4, 0.25])
    np.testing.assert_allclose(places['follower_2'].hands_xy, [[-1.2, -0.15], [-1.2, -0.35]])
    assert places['leader'].stance_xy == pytest.approx([1.4, 0.0])


def test_a_carriers_own_overrides_and_map_reach_only_its_file():
    s = parse_scenario(_three(
        carriers=[LEADER, {'role': 'follower', 'grasp': {'edge': 'back', 'at': 0.25},
                           'admittance': {'stiffness': [30.0, 30.0, 100.0]}, 'planner': {'kp': [1.1, 1.2]},
                           'wbc': {'w_hand': 200.0}},
                  {'role': 'follower', 'grasp': {'edge': 'back', 'at': -0.25}}],
        obstacles=[{'kind': 'cylinder', 'x': 1.0, 'y': -0.5, 'radius': 0.05, 'height': 0.1,
                    'known_to': ['follower_2']}]))
    one, two = follower_params(s, 'follower_1'), follower_params(s, 'follower_2')
    assert one['admittance']['stiffness_npm'] == [30.0, 30.0, 100.0] and one['planner']['kp'] == [1.1, 1.2]
    assert one['wbc'] == {'w_hand': 200.0}
    assert 'obstacles' not in one and two == {'obstacles': [{'x': 1.0, 'y': -0.5, 'radius_m': 0.05}]}


@pytest.mark.parametrize(
    ('data', 'key', 'words'),
    [
        (_carriers(LEADER, dict(LEADER), BACK), 'carriers[1].role', 'second leader'),
        (_carriers(BACK, {'role': 'follower', 'grasp': {'edge': 'left'}}), 'carriers', 'no leader'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'edge': 'back', 'at': 0.1}},
                   {'role': 'follower', 'grasp': {'edge': 'back', 'at': -0.1}}), 'carriers[2].grasp', 'overlaps'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'edge': 'back', 'at': 0.35}}), 'carriers[1].grasp.at',
         'off the back edge'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'edge': 'top'}}), 'carriers[1].grasp.edge',
         'expected one of'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'handle': 'back'}}), 'carriers[1].grasp',
         'held at one of its edges'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'edge': 'back', 'handle': 'back'}}), 'carriers[1].grasp.edge',
         'exactly one'),
        (_carriers({'role': 'leader', 'grasp': {'edge': 'back'}}, {'role': 'follower', 'grasp': {'edge': 'front'}}),
         'carriers[0].grasp.edge', 'leader holds the front'),
        (_carriers({'role': 'boss', 'grasp': {'edge': 'front'}}, BACK), 'carriers[0].role', 'expected one of'),
        (_carriers({'role': 'follower'}, LEADER), 'carriers[0].grasp', 'required'),
        (_carriers(LEADER, {'role': 'follower', 'grasp': {'edge': 'back'}, 'admittance': {'stiffness': [1, -1, 1]}}),
         'carriers[1].admittance.stiffness', ''),
        (_carriers({**LEADER, 'planner': {'kp': [1.0, 1.0]}}, BACK), 'carriers[0].planner', 'only a follower'),
        (_carriers(LEADER, {**BACK, 'colour': 'red'}), 'carriers[1].colour', 'unknown key'),
        (_carriers(LEADER, {**BACK, 'wbc': {'w_hands': 200.0}}), 'carriers[1].wbc.w_hands', 'unknown key'),
        (_carriers(LEADER, {**BACK, 'wbc': {'w_hand': -1.0}}), 'carriers[1].wbc.w_hand', ''),
        (_carriers({**LEADER, 'wbc': {'w_hand': 200.0}}, BACK), 'carriers[0].wbc', 'only a follower'),
        (_three(obstacles=[{'kind': 'cylinder', 'x': 1, 'y': 0, 'radius': 0.1, 'height': 1,
                            'known_to': ['follower_3']}]), 'obstacles[0].known_to[0]', 'follower_1'),
        (_three(faults=[{'t': 1.0, 'kind': 'push', 'agent': 'follower_4', 'force': [1, 0, 0], 'duration': 0.1}]),
         'faults[0].agent', 'follower_2'),
    ],
)
def test_bad_carriers_name_the_key(data, key, words):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.key == key
    assert words in info.value.message


def test_new_objects_have_the_issues_sizes():
    assert (OBJECTS['long_table'].length_m, OBJECTS['long_table'].width_m) == (2.4, 0.8)
    assert set(OBJECTS['stretcher'].sides) == {'front', 'back'}
    assert load_scenario('n4_stretcher').carrier_names == ('leader', 'follower_1', 'follower_2', 'follower_3')
    assert load_scenario('n3_human').robot_names == ('follower_1', 'follower_2')
