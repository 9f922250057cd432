"""Each agent's own parameter file, built from a scenario: the one file the launcher gives an agent node and
the in-process runner loads, so both run the same agents.

The follower's holds the scenario's follower admittance overrides and the obstacles on the follower's own
map, and nothing else of the scenario (no task, no partner, no object pose). The leader's holds its task,
its stance distance and its own map (:class:`coop_control.task.LeaderParams`).
"""

from __future__ import annotations

import pathlib
import tempfile

import yaml

from coop_control.admittance import FOLLOWER_ADMITTANCE
from coop_control.follower_config import FollowerConfig, load_follower_config
from coop_control.robot_model import RobotModel
from coop_control.task import LeaderParams
from coop_sim.coop_world import stance_distance_m
from coop_sim.scenario import Scenario

FOLLOWER_PARAMS_FILE = 'follower_params.yaml'
LEADER_PARAMS_FILE = 'leader_params.yaml'


def follower_params(scenario: Scenario) -> dict:
    """The follower's parameter mapping: ``admittance`` overrides and ``obstacles`` (its own map), where set."""
    data = {}
    if scenario.follower_admittance != FOLLOWER_ADMITTANCE:
        data['admittance'] = {k: list(v) if isinstance(v, list | tuple) else v
                              for k, v in scenario.follower_admittance.to_dict().items()}
    obstacles = scenario.planner_map('follower')
    if obstacles:
        data['obstacles'] = obstacles
    return data


def write_follower_params(scenario: Scenario, path: pathlib.Path) -> pathlib.Path:
    """Write :func:`follower_params` of ``scenario`` as YAML to ``path``; returns ``path``."""
    path.write_text(yaml.safe_dump(follower_params(scenario)))
    return path


def follower_config(scenario: Scenario) -> FollowerConfig:
    """The follower a launch of ``scenario`` runs: its parameter file written and read back as the node reads it."""
    with tempfile.TemporaryDirectory(prefix='coop_follower_') as tmp:
        return load_follower_config(write_follower_params(scenario, pathlib.Path(tmp) / FOLLOWER_PARAMS_FILE))


def leader_params(scenario: Scenario, robot: RobotModel) -> LeaderParams:
    """The leader's parameters: the scenario's task, the world's stance distance for ``robot``, its own map."""
    return scenario.leader_params(stance_distance_m(robot))


def write_leader_params(scenario: Scenario, robot: RobotModel, path: pathlib.Path) -> pathlib.Path:
    """Write :func:`leader_params` of ``scenario`` as YAML to ``path``; returns ``path``."""
    leader_params(scenario, robot).to_yaml(path)
    return path
