"""What the follower is told, from its own YAML file: no task, no partner, no object pose. No ROS."""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Mapping

from coop_control.admittance import FOLLOWER_ADMITTANCE, AdmittanceParams
from coop_control.follower_planner import FollowerPlannerParams
from coop_control.follower_role import FollowerRole
from coop_control.grasp_guard import GraspGuardParams
from coop_control.obstacles import Obstacle
from coop_control.params import ParameterError, read_yaml
from coop_control.robot_model import RobotModel
from coop_control.wbc import WbcParams


@dataclasses.dataclass(frozen=True)
class FollowerConfig:
    """The follower's admittance, footstep planner, own obstacle map, grasp guard and whole-body QP overrides
    (``wbc``: :class:`coop_control.wbc.WbcParams` fields set over the weights its MPC state takes)."""

    admittance: AdmittanceParams = FOLLOWER_ADMITTANCE
    planner: FollowerPlannerParams = dataclasses.field(default_factory=FollowerPlannerParams)
    obstacles: tuple[Obstacle, ...] = ()
    grasp_guard: GraspGuardParams = dataclasses.field(default_factory=GraspGuardParams)
    wbc: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def role(self, robot: RobotModel) -> FollowerRole:
        return FollowerRole(robot, admittance=self.admittance, planner=self.planner, obstacles=self.obstacles,
                            grasp_guard=self.grasp_guard, wbc=self.wbc)


def load_follower_config(path: str | pathlib.Path | None) -> FollowerConfig:
    """The follower's own YAML file (None: the paper's defaults).

    Keys, all optional: ``admittance`` (AdmittanceParams), ``planner`` (FollowerPlannerParams),
    ``grasp_guard`` (GraspGuardParams), ``obstacles`` (list of ``{x, y, radius_m}`` in the follower's own map),
    ``wbc`` (some WbcParams fields, e.g. ``{w_hand: 200}``: set over the weights of its MPC state).
    """
    data = (read_yaml(path) or {}) if path is not None else {}
    if not isinstance(data, dict):
        raise ParameterError('', f'{path}: expected a mapping at the top level')
    known = ('admittance', 'planner', 'grasp_guard', 'obstacles', 'wbc')
    unknown = set(data) - set(known)
    if unknown:
        raise ParameterError(sorted(unknown)[0], f'unknown key (known keys: {", ".join(known)})')
    admittance = AdmittanceParams.from_dict(data.get('admittance'), prefix='admittance')
    planner = FollowerPlannerParams.from_dict(data.get('planner'), prefix='planner')
    guard = GraspGuardParams.from_dict(data.get('grasp_guard'), prefix='grasp_guard')
    wbc = WbcParams.overrides_from_dict(data.get('wbc'), prefix='wbc')
    obstacles = []
    for i, o in enumerate(data.get('obstacles') or []):
        try:
            obstacles.append(Obstacle(float(o['x']), float(o['y']), float(o['radius_m'])))
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(f'obstacles[{i}]', f'expected {{x, y, radius_m}}, got {o!r} ({exc})') from None
    return FollowerConfig(admittance, planner, tuple(obstacles), guard, wbc)
