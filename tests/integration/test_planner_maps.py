"""Each robot's footstep planner gets its own map from the scenario, and only its own."""

from __future__ import annotations

import sys

from conftest import REPO_ROOT

from coop_sim.coop_world import CoopWorld
from coop_sim.inprocess import build_roles
from coop_sim.scenario import load_scenario


def test_leader_and_follower_planners_get_the_obstacles_known_to_them(tmp_path):
    sys.path.insert(0, str(REPO_ROOT / 'scripts'))
    from run_scenario import write_follower_params

    for name, leader_count, follower_count in (('s2', 3, 3), ('s4', 0, 1)):
        scenario = load_scenario(name)
        params = tmp_path / f'{name}_follower.yaml'
        write_follower_params(scenario, params)                  # the file the follower node is given
        roles = build_roles(CoopWorld(scenario), params)
        assert len(roles['leader'].planner.obstacles) == leader_count, name
        assert len(roles['follower'].planner.obstacles) == follower_count, name
    cylinder = roles['follower'].planner.obstacles[0]           # s4: the low cylinder, the follower's alone
    assert (cylinder.x, cylinder.y) == (-1.0, 0.6)
