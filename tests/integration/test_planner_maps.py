"""Each robot's footstep planner gets its own map from the scenario, and only its own."""

from __future__ import annotations

import pytest

from coop_control.admittance import FOLLOWER_ADMITTANCE
from coop_sim.agent_files import write_follower_params
from coop_sim.coop_world import CoopWorld
from coop_sim.inprocess import build_roles
from coop_sim.scenario import load_scenario


def test_leader_and_follower_planners_get_the_obstacles_known_to_them(tmp_path):
    for name, leader_count, follower_count in (('s2', 3, 3), ('s4', 0, 1)):
        scenario = load_scenario(name)
        params = tmp_path / f'{name}_follower.yaml'
        write_follower_params(scenario, params)                  # the file the follower node is given
        roles = build_roles(CoopWorld(scenario), params)
        assert len(roles['leader'].planner.obstacles) == leader_count, name
        assert len(roles['follower'].planner.obstacles) == follower_count, name
    cylinder = roles['follower'].planner.obstacles[0]           # s4: the low cylinder, the follower's alone
    assert (cylinder.x, cylinder.y) == (-1.0, 0.6)


@pytest.mark.parametrize('name', ['s2', 's4'])
def test_without_a_file_the_in_process_follower_is_the_launched_one(tmp_path, name):
    scenario = load_scenario(name)
    world = CoopWorld(scenario)
    launched = build_roles(world, write_follower_params(scenario, tmp_path / 'follower.yaml'))['follower']
    default = build_roles(world)['follower']
    assert default.planner.obstacles == launched.planner.obstacles and default.planner.obstacles
    assert default.hands[0].params == launched.hands[0].params
    if name == 's4':                  # s4 sets the follower's admittance: the overrides are not dropped
        assert default.hands[0].params != FOLLOWER_ADMITTANCE
