"""Each agent's own parameter file, built from a scenario: the one file the launcher gives an agent node and
the in-process runner loads, so both run the same agents.

A follower's holds its admittance, planner and whole-body QP overrides (the scenario's ``follower``, or its own
entry of ``carriers:``) and the obstacles on its own map, and nothing else of the scenario (no task, no partner, no
object pose, not how many others carry). The leader's holds its task, its stance centre in the object frame
and its own map (:class:`coop_control.task.LeaderParams`). Each agent is named by its ROS namespace
(``leader``, ``follower``, or ``follower_1``, ... with more followers).
"""

from __future__ import annotations

import pathlib
import tempfile

import numpy as np
import yaml

from coop_control.admittance import FOLLOWER_ADMITTANCE
from coop_control.follower_config import FollowerConfig, load_follower_config
from coop_control.robot_model import RobotModel
from coop_control.task import LeaderParams
from coop_sim.scenario import Scenario

FOLLOWER_PARAMS_FILE = 'follower_params.yaml'
LEADER_PARAMS_FILE = 'leader_params.yaml'


def params_file(agent: str) -> str:
    """The file name of ``agent``'s own parameters in a run's directory (``follower_params.yaml``, ...)."""
    return f'{agent}_params.yaml'


def _plain(value):
    """Parameters as YAML-safe values (tuples become lists)."""
    if hasattr(value, 'to_dict'):
        value = value.to_dict()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return [_plain(v) for v in value] if isinstance(value, list | tuple) else value


def follower_params(scenario: Scenario, name: str = 'follower') -> dict:
    """Follower ``name``'s parameter mapping: ``admittance``, ``planner`` and ``wbc`` overrides and ``obstacles`` (its
    own map), where set."""
    data = {}
    admittance, planner = scenario.follower_overrides(name)
    if admittance != FOLLOWER_ADMITTANCE:
        data['admittance'] = _plain(admittance)
    if planner is not None:
        data['planner'] = _plain(planner)
    wbc = scenario.follower_wbc(name)
    if wbc:
        data['wbc'] = wbc
    obstacles = scenario.planner_map(name)
    if obstacles:
        data['obstacles'] = obstacles
    return data


def write_follower_params(scenario: Scenario, path: pathlib.Path, name: str = 'follower') -> pathlib.Path:
    """Write :func:`follower_params` of ``scenario``'s follower ``name`` as YAML to ``path``; returns ``path``."""
    path.write_text(yaml.safe_dump(follower_params(scenario, name)))
    return path


def follower_config(scenario: Scenario, name: str = 'follower') -> FollowerConfig:
    """Follower ``name`` as a launch of ``scenario`` runs it: its parameter file written and read back as the node
    reads it."""
    with tempfile.TemporaryDirectory(prefix='coop_follower_') as tmp:
        return load_follower_config(write_follower_params(scenario, pathlib.Path(tmp) / params_file(name), name))


def leader_params(scenario: Scenario, robot: RobotModel) -> LeaderParams:
    """The leader's parameters: the scenario's task, where the world placed its stance (object frame: the grasp
    plus ``robot``'s reach), its own map."""
    place = scenario.placement('leader')
    stance = place.grasp_xy + float(robot.spec.hand_target_m[0]) * (place.stance_xy - place.grasp_xy) / np.linalg.norm(
        place.stance_xy - place.grasp_xy)
    return scenario.leader_params(float(stance[0]), float(stance[1]))


def write_leader_params(scenario: Scenario, robot: RobotModel, path: pathlib.Path) -> pathlib.Path:
    """Write :func:`leader_params` of ``scenario`` as YAML to ``path``; returns ``path``."""
    leader_params(scenario, robot).to_yaml(path)
    return path
