"""Scenario files: loading and validation (errors name the key) through :class:`coop_control.params.Params`.

A scenario is a YAML file (``coop_sim/scenarios/*.yaml`` or any path) with the schema of
ARCHITECTURE.md; :func:`load_scenario` accepts a bundled name (``s1``) or a path. The leader's task
(velocity and lift profiles, the reference path) is a :class:`coop_control.task.Task`.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Mapping
from typing import Any, Self

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE, AdmittanceParams
from coop_control.obstacles import Obstacle
from coop_control.params import (
    ParameterError,
    Params,
    read_yaml,
    require_choice,
    require_non_negative,
    require_positive,
)
from coop_control.task import LeaderParams, Task

SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / 'scenarios'
SCENARIO_ATTACHMENT = 'scenario.yaml'     # a run's recording carries its scenario file under this name

OBJECT_KINDS = ('table', 'bar')
GRASPS = ('side_by_side', 'one_handle')
LEADER_KINDS = ('robot', 'human')
AGENTS = ('leader', 'follower')
FAULT_KINDS = ('push', 'wrench_nan', 'sensor_dropout', 'leader_crash', 'object_mass')
FAULT_KEYS = {'push': ('agent', 'force', 'duration'), 'wrench_nan': ('agent', 'duration'),
              'sensor_dropout': ('agent', 'duration'), 'leader_crash': (), 'object_mass': ('mass',)}


class ScenarioError(ParameterError):
    """A scenario file is missing, malformed, or holds an unknown key or a bad value."""


@dataclasses.dataclass(frozen=True)
class ObjectSpec(Params):
    """The carried object; ``grasp: one_handle``: both hands on one vertical handle (the degenerate axis)."""

    KEYS = {'kind': 'kind', 'mass': 'mass_kg', 'grasp': 'grasp'}

    kind: str = 'table'
    mass_kg: float = 10.0
    grasp: str = 'side_by_side'

    def validate(self) -> None:
        require_choice(self, 'kind', OBJECT_KINDS)
        require_positive(self, 'mass_kg')
        require_choice(self, 'grasp', GRASPS)
        if self.grasp == 'one_handle' and self.kind != 'bar':
            raise ParameterError('grasp', 'one_handle needs object.kind: bar (its handles are vertical)')


@dataclasses.dataclass(frozen=True)
class ScenarioObstacle(Obstacle):
    """An obstacle of the scenario's world (it has a height); ``known_to``: whose footstep planner maps it."""

    KEYS = {'kind': 'kind', 'x': 'x', 'y': 'y', 'radius': 'radius_m', 'height': 'height_m', 'size': 'size_m',
            'yaw': 'yaw_rad', 'known_to': 'known_to'}
    REQUIRED = ('kind',)
    SHAPE_KEYS = {'cylinder': ('radius', 'height'), 'box': ('size',)}

    known_to: tuple[str, ...] = AGENTS

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, prefix: str = '',
                  keys: Mapping[str, str] | None = None) -> Self:
        """The keys of the entry's own ``kind``: ``radius`` and ``height`` for a cylinder, ``size`` for a box."""
        kind = data.get('kind') if isinstance(data, Mapping) else None
        shape = cls.SHAPE_KEYS.get(kind) if isinstance(kind, str) else None
        if shape is not None and keys is None:
            keys = {k: name for k, name in cls.KEYS.items() if k not in ('radius', 'height', 'size') or k in shape}
        return super().from_dict(data, prefix, keys)

    def validate(self) -> None:
        super().validate()
        require_positive(self, 'height_m')
        require_choice(self, 'known_to', AGENTS)


@dataclasses.dataclass(frozen=True)
class FaultSpec(Params):
    """A fault the sim injects at ``t_s``: ``push`` (force on the agent's torso, world frame, for
    ``duration_s``), ``wrench_nan`` (the agent's wrist wrenches become NaN), ``sensor_dropout`` (the agent's
    sensors are not published), ``leader_crash`` (the leader process is killed; its servos hold the last
    command), ``object_mass`` (the object's mass becomes ``mass_kg``)."""

    KEYS = {'t': 't_s', 'kind': 'kind', 'agent': 'agent', 'duration': 'duration_s', 'force': 'force_n',
            'mass': 'mass_kg'}

    kind: str
    t_s: float
    agent: str = ''
    duration_s: float = 0.0
    force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass_kg: float = 0.0

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, prefix: str = '',
                  keys: Mapping[str, str] | None = None) -> Self:
        """The keys of the entry's own ``kind`` (:data:`FAULT_KEYS`), each of them required."""
        kind = data.get('kind') if isinstance(data, Mapping) else None
        if isinstance(kind, str) and kind in FAULT_KEYS and keys is None:
            keys = {k: cls.KEYS[k] for k in ('t', 'kind', *FAULT_KEYS[kind])}
            for k in keys:
                if k not in data:
                    raise ParameterError(f'{prefix}.{k}' if prefix else k, f'required for a {kind} fault')
        return super().from_dict(data, prefix, keys)

    def validate(self) -> None:
        require_choice(self, 'kind', FAULT_KINDS)
        require_non_negative(self, 't_s')
        needs = FAULT_KEYS[self.kind]
        if 'agent' in needs:
            require_choice(self, 'agent', AGENTS)
        if 'duration' in needs:
            require_positive(self, 'duration_s')
        if 'mass' in needs:
            require_positive(self, 'mass_kg')

    def started(self, t_s: float) -> bool:
        """``t_s`` is at or past the fault's time (summed simulator time: 3.9999999 means 4.0)."""
        return t_s + 1e-9 >= self.t_s

    def active(self, t_s: float) -> bool:
        """Within [t, t + duration) (instantaneous kinds: from t on)."""
        if self.kind in ('leader_crash', 'object_mass'):
            return self.started(t_s)
        return self.started(t_s) and t_s + 1e-9 < self.t_s + self.duration_s


@dataclasses.dataclass(frozen=True)
class HumanHandsSpec(Params):
    """The compliant hands of a human leader (``leader.kind: human``): a spring-damper per hand between
    where the human wants the handle and where it is, plus the human's share of the object's weight.
    Stiffness and damping are per hand and axis (a relaxed human arm: a few hundred N/m); the rotational
    terms keep the object level (roll, pitch); the human lets go when a hand is dragged ``release_m`` from
    its target."""

    KEYS = {'stiffness': 'stiffness_npm', 'damping': 'damping_nspm', 'rotational_stiffness':
            'rotational_stiffness_nmprad', 'rotational_damping': 'rotational_damping_nmsprad', 'release': 'release_m'}

    stiffness_npm: float = 400.0
    damping_nspm: float = 60.0
    rotational_stiffness_nmprad: float = 40.0
    rotational_damping_nmsprad: float = 8.0
    release_m: float = 0.25

    def validate(self) -> None:
        require_positive(self, *self.KEYS.values())


@dataclasses.dataclass(frozen=True)
class LeaderSpec(Task):
    """The leader of the scenario: a robot or a human (``human``: its hands), and its task."""

    KEYS = {'kind': 'kind', 'velocity_profile': 'velocity_profile', 'lift_profile': 'lift_profile',
            'human': 'human'}
    REQUIRED = ('velocity_profile',)

    kind: str = 'robot'
    human: HumanHandsSpec = HumanHandsSpec()

    def validate(self) -> None:
        super().validate()
        require_choice(self, 'kind', LEADER_KINDS)
        if self.kind != 'human' and self.human != HumanHandsSpec():
            raise ParameterError('human', 'only meaningful with leader.kind: human')

    @property
    def task(self) -> Task:
        return Task(self.velocity_profile, self.lift_profile)


@dataclasses.dataclass(frozen=True)
class SensorSpec(Params):
    """Standard deviations of the wrist force/torque noise the sim adds."""

    KEYS = {'force_noise_std': 'force_noise_std_n', 'torque_noise_std': 'torque_noise_std_nm'}

    force_noise_std_n: float = 0.5
    torque_noise_std_nm: float = 0.05

    def validate(self) -> None:
        require_non_negative(self, 'force_noise_std_n', 'torque_noise_std_nm')


FOLLOWER_KEYS = {'stiffness': 'stiffness_npm', 'damping': 'damping_nspm', 'mass': 'mass_kg'}


@dataclasses.dataclass(frozen=True)
class Scenario(Params):
    """One scenario file. ``follower_admittance``: the follower's gains with the scenario's ``follower``
    overrides (its own parameter file carries them); ``source``: the file it was read from."""

    KEYS = {'name': 'name', 'duration': 'duration_s', 'object': 'object', 'leader': 'leader',
            'obstacles': 'obstacles', 'follower': 'follower_admittance', 'sensors': 'sensors', 'seed': 'seed',
            'faults': 'faults'}
    REQUIRED = ('leader',)

    name: str
    duration_s: float
    object: ObjectSpec = ObjectSpec()
    leader: LeaderSpec = LeaderSpec()
    obstacles: tuple[ScenarioObstacle, ...] = ()
    follower_admittance: AdmittanceParams = dataclasses.field(default=FOLLOWER_ADMITTANCE,
                                                              metadata={'keys': FOLLOWER_KEYS})
    sensors: SensorSpec = SensorSpec()
    seed: int = 0
    source: str = ''
    faults: tuple[FaultSpec, ...] = ()

    def validate(self) -> None:
        if not self.name:
            raise ParameterError('name', 'expected a non-empty string')
        require_positive(self, 'duration_s')
        if self.leader.kind == 'robot':
            return
        for i, f in enumerate(self.faults):
            if f.kind == 'leader_crash':
                raise ParameterError(f'faults[{i}].kind', 'leader_crash needs a leader robot')
            if f.agent == 'leader':
                raise ParameterError(f'faults[{i}].agent', 'this scenario has no leader robot')

    def active_faults(self, t_s: float, kind: str, agent: str | None = None) -> list[FaultSpec]:
        return [f for f in self.faults if f.kind == kind and (agent is None or f.agent == agent) and f.active(t_s)]

    def velocity_at(self, t_s: float) -> tuple[float, float, float]:
        """Commanded object twist (vx, vy in the object frame, yaw rate) at ``t_s``."""
        return self.leader.velocity_at(t_s)

    def lift_at(self, t_s: float) -> float:
        """Commanded object height offset (m) at ``t_s``."""
        return self.leader.lift_at(t_s)

    def reference_pose(self, t_s: float) -> np.ndarray:
        """Reference object pose (x, y, yaw) at ``t_s``."""
        return self.leader.reference_pose(t_s)

    def reference_path(self, times_s) -> np.ndarray:
        """(n, 3) reference object poses (x, y, yaw) at ``times_s``."""
        return self.leader.reference_path(times_s)

    def obstacles_for(self, agent: str) -> tuple[ScenarioObstacle, ...]:
        """The obstacles in ``agent``'s own map (its footstep planner's parameter)."""
        return tuple(o for o in self.obstacles if agent in o.known_to)

    def planner_map(self, agent: str) -> list[dict[str, float]]:
        """``agent``'s own map as its parameter file holds it: ``{x, y, radius_m}``, the circle about each
        footprint (:class:`coop_control.obstacles.Obstacle` fields)."""
        return [{'x': o.x, 'y': o.y, 'radius_m': o.footprint_radius_m} for o in self.obstacles_for(agent)]

    def leader_params(self, stance_distance_m: float) -> LeaderParams:
        """The leader's own parameter file: the scenario's task, the world's stance distance, its own map."""
        obstacles = tuple(Obstacle(**o) for o in self.planner_map('leader'))
        return LeaderParams(stance_distance_m, self.leader.task, obstacles)


def parse_scenario(data: Any, source: str = '<mapping>') -> Scenario:
    """Validate a scenario mapping; every error is a :class:`ScenarioError` naming the dotted key."""
    try:
        return dataclasses.replace(Scenario.from_dict(data), source=source)
    except ParameterError as exc:
        raise ScenarioError(exc.key, exc.message) from None


def scenario_path(name_or_path: str | pathlib.Path) -> pathlib.Path:
    """A bundled scenario name (``s1``) or a path to a YAML file."""
    candidate = pathlib.Path(name_or_path)
    if candidate.suffix in ('.yaml', '.yml') or candidate.exists():
        return candidate
    bundled = SCENARIO_DIR / f'{name_or_path}.yaml'
    if bundled.exists():
        return bundled
    known = ', '.join(sorted(p.stem for p in SCENARIO_DIR.glob('*.yaml')))
    raise ScenarioError('', f'no scenario named {name_or_path!r} (bundled: {known}) and no such file')


def load_scenario(name_or_path: str | pathlib.Path) -> Scenario:
    path = scenario_path(name_or_path)
    data = read_yaml(path, ScenarioError)
    try:
        return parse_scenario(data, source=str(path))
    except ScenarioError as exc:
        raise ScenarioError(exc.key, f'{path}: {exc.message}') from None


def bundled_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob('*.yaml'))
