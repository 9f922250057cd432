"""Scenario files: loading, validation (errors name the key) and the reference object path.

A scenario is a YAML file (``coop_sim/scenarios/*.yaml`` or any path) with the schema of
ARCHITECTURE.md; :func:`load_scenario` accepts a bundled name (``s1``) or a path. The reference path
is the integral of the commanded object velocity, expressed in the object's own frame like a
``cmd_vel`` Twist: ``yaw' = yaw_rate``, ``p' = R(yaw) (vx, vy)``.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from coop_control.params import ParameterError, read_yaml

SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / 'scenarios'

OBJECT_KINDS = ('table', 'bar')
GRASPS = ('side_by_side', 'one_handle')
LEADER_KINDS = ('robot', 'human')
OBSTACLE_KINDS = ('cylinder', 'box')
AGENTS = ('leader', 'follower')
FAULT_KINDS = ('push', 'wrench_nan', 'sensor_dropout', 'leader_crash', 'object_mass')


class ScenarioError(ParameterError):
    """A scenario file is missing, malformed, or holds an unknown key or a bad value."""


@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    kind: str = 'table'
    mass_kg: float = 10.0
    grasp: str = 'side_by_side'     # 'one_handle': both hands on one vertical handle (the degenerate axis)


@dataclasses.dataclass(frozen=True)
class ObstacleSpec:
    """A cylinder (radius, height) or an axis-aligned box (size) standing on the floor at (x, y)."""

    kind: str
    x: float
    y: float
    radius_m: float = 0.0
    height_m: float = 0.0
    size_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    known_to: tuple[str, ...] = AGENTS   # whose footstep planner maps it

    @property
    def footprint_radius_m(self) -> float:
        """Radius of the smallest circle holding the footprint (the planners' circular obstacle)."""
        if self.kind == 'cylinder':
            return self.radius_m
        return 0.5 * math.hypot(self.size_m[0], self.size_m[1])


@dataclasses.dataclass(frozen=True)
class FaultSpec:
    """A fault the sim injects at ``t_s`` (issue 8): ``push`` (force on the agent's torso, world frame, for
    ``duration_s``), ``wrench_nan`` (the agent's wrist wrenches become NaN), ``sensor_dropout`` (the agent's
    sensors are not published), ``leader_crash`` (the leader process is killed; its servos hold the last
    command), ``object_mass`` (the object's mass becomes ``mass_kg``)."""

    kind: str
    t_s: float
    agent: str = ''
    duration_s: float = 0.0
    force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass_kg: float = 0.0

    def started(self, t_s: float) -> bool:
        """``t_s`` is at or past the fault's time (summed simulator time: 3.9999999 means 4.0)."""
        return t_s + 1e-9 >= self.t_s

    def active(self, t_s: float) -> bool:
        """Within [t, t + duration) (instantaneous kinds: from t on)."""
        if self.kind in ('leader_crash', 'object_mass'):
            return self.started(t_s)
        return self.started(t_s) and t_s + 1e-9 < self.t_s + self.duration_s


@dataclasses.dataclass(frozen=True)
class HumanHandsSpec:
    """The compliant hands of a human leader (``leader.kind: human``): a spring-damper per hand between
    where the human wants the handle and where it is, plus the human's share of the object's weight."""

    stiffness_npm: float = 400.0          # per hand, each axis (a relaxed human arm: a few hundred N/m)
    damping_nspm: float = 60.0
    rotational_stiffness_nmprad: float = 40.0   # wrists keep the object level (roll, pitch)
    rotational_damping_nmsprad: float = 8.0
    release_m: float = 0.25               # the human lets go when a hand is dragged this far from its target


@dataclasses.dataclass(frozen=True)
class LeaderSpec:
    kind: str = 'robot'
    velocity_profile: tuple[tuple[float, float, float, float], ...] = ((0.0, 0.0, 0.0, 0.0),)
    lift_profile: tuple[tuple[float, float], ...] = ()
    human: HumanHandsSpec = HumanHandsSpec()


@dataclasses.dataclass(frozen=True)
class SensorSpec:
    force_noise_std_n: float = 0.5
    torque_noise_std_nm: float = 0.05


@dataclasses.dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    object: ObjectSpec
    leader: LeaderSpec
    obstacles: tuple[ObstacleSpec, ...] = ()
    follower_admittance: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    sensors: SensorSpec = SensorSpec()
    seed: int = 0
    source: str = ''
    faults: tuple[FaultSpec, ...] = ()

    def active_faults(self, t_s: float, kind: str, agent: str | None = None) -> list[FaultSpec]:
        return [f for f in self.faults if f.kind == kind and (agent is None or f.agent == agent) and f.active(t_s)]

    def velocity_at(self, t_s: float) -> tuple[float, float, float]:
        """Commanded object twist (vx, vy in the object frame, yaw rate) at time ``t_s``."""
        return velocity_at(self.leader.velocity_profile, t_s)

    def lift_at(self, t_s: float) -> float:
        """Commanded object height offset (m) at ``t_s``, linear between the profile's points."""
        profile = self.leader.lift_profile
        if not profile:
            return 0.0
        times = [p[0] for p in profile]
        heights = [p[1] for p in profile]
        return float(np.interp(t_s, times, heights))

    def reference_pose(self, t_s: float) -> np.ndarray:
        """Reference object pose (x, y, yaw) at ``t_s``: the exact integral of the velocity profile."""
        return reference_pose(self.leader.velocity_profile, t_s)

    def obstacles_for(self, agent: str) -> tuple[ObstacleSpec, ...]:
        """The obstacles in ``agent``'s own map (its footstep planner's parameter)."""
        return tuple(o for o in self.obstacles if agent in o.known_to)

    def planner_map(self, agent: str) -> list[dict[str, float]]:
        """``agent``'s own map as its footstep planner takes it: ``{x, y, radius_m}`` circles around each
        footprint (the follower's parameter file holds exactly this list)."""
        return [{'x': o.x, 'y': o.y, 'radius_m': o.footprint_radius_m} for o in self.obstacles_for(agent)]


def velocity_at(profile: Sequence[Sequence[float]], t_s: float) -> tuple[float, float, float]:
    current = (0.0, 0.0, 0.0)
    for t0, vx, vy, wz in profile:
        if t_s >= t0:
            current = (vx, vy, wz)
        else:
            break
    return current


def reference_pose(profile: Sequence[Sequence[float]], t_s: float) -> np.ndarray:
    """Integrate piecewise-constant (vx, vy, yaw rate) in the moving frame; arcs are integrated exactly."""
    x = y = yaw = 0.0
    breaks = [p[0] for p in profile] + [math.inf]
    for k, (t0, vx, vy, wz) in enumerate(profile):
        if t_s <= t0:
            break
        dt = min(t_s, breaks[k + 1]) - t0
        if abs(wz) < 1e-12:
            c, s = math.cos(yaw), math.sin(yaw)
            x += (c * vx - s * vy) * dt
            y += (s * vx + c * vy) * dt
        else:
            # integral of R(yaw + wz tau) (vx, vy) over tau in [0, dt]
            y1 = yaw + wz * dt
            sx = (math.sin(y1) - math.sin(yaw)) / wz
            cx = (math.cos(yaw) - math.cos(y1)) / wz
            x += vx * sx - vy * cx
            y += vx * cx + vy * sx
        yaw += wz * dt
    return np.array([x, y, yaw])


# ----------------------------------------------------------------------------------------------
# Parsing


def _mapping(value: Any, key: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(key, f'expected a mapping, got {value!r}')
    return value


def _check_keys(data: Mapping[str, Any], allowed: Sequence[str], prefix: str) -> None:
    for k in data:
        if k not in allowed:
            dotted = f'{prefix}.{k}' if prefix else str(k)
            raise ScenarioError(dotted, f'unknown key (known keys: {", ".join(allowed)})')


def _number(value: Any, key: str, *, positive: bool = False, non_negative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(key, f'expected a finite number, got {value!r}')
    if positive and value <= 0:
        raise ScenarioError(key, f'must be positive, got {value!r}')
    if non_negative and value < 0:
        raise ScenarioError(key, f'must not be negative, got {value!r}')
    return float(value)


def _choice(value: Any, key: str, choices: Sequence[str]) -> str:
    if value not in choices:
        raise ScenarioError(key, f'expected one of {", ".join(choices)}, got {value!r}')
    return value


def _rows(value: Any, key: str, width: int) -> tuple[tuple[float, ...], ...]:
    if not isinstance(value, list | tuple) or not value:
        raise ScenarioError(key, f'expected a non-empty list of [{width} numbers] rows, got {value!r}')
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list | tuple) or len(row) != width:
            raise ScenarioError(f'{key}[{i}]', f'expected {width} numbers, got {row!r}')
        rows.append(tuple(_number(v, f'{key}[{i}][{j}]') for j, v in enumerate(row)))
    times = [r[0] for r in rows]
    if any(b <= a for a, b in zip(times, times[1:], strict=False)) or times[0] < 0:
        raise ScenarioError(key, f'start times must be >= 0 and strictly increasing, got {times}')
    return tuple(rows)


def _parse_obstacle(data: Any, key: str) -> ObstacleSpec:
    data = _mapping(data, key)
    kind = _choice(data.get('kind'), f'{key}.kind', OBSTACLE_KINDS)
    common = ('kind', 'x', 'y', 'known_to', 'yaw')
    if kind == 'cylinder':
        _check_keys(data, (*common, 'radius', 'height'), key)
        extra = {
            'radius_m': _number(data.get('radius'), f'{key}.radius', positive=True),
            'height_m': _number(data.get('height'), f'{key}.height', positive=True),
        }
    else:
        _check_keys(data, (*common, 'size'), key)
        size = data.get('size')
        if not isinstance(size, list | tuple) or len(size) != 3:
            raise ScenarioError(f'{key}.size', f'expected [sx, sy, sz] in m, got {size!r}')
        sizes = tuple(_number(v, f'{key}.size[{i}]', positive=True) for i, v in enumerate(size))
        extra = {'size_m': sizes, 'height_m': sizes[2]}
    known_to = data.get('known_to', list(AGENTS))
    if isinstance(known_to, str):
        known_to = [known_to]
    if not isinstance(known_to, list | tuple):
        raise ScenarioError(f'{key}.known_to', f'expected a list of agents, got {known_to!r}')
    for i, a in enumerate(known_to):
        _choice(a, f'{key}.known_to[{i}]', AGENTS)
    return ObstacleSpec(
        kind=kind,
        x=_number(data.get('x'), f'{key}.x'),
        y=_number(data.get('y'), f'{key}.y'),
        yaw_rad=_number(data.get('yaw', 0.0), f'{key}.yaw'),
        known_to=tuple(known_to),
        **extra,
    )


def _parse_fault(data: Any, key: str, leader_kind: str) -> FaultSpec:
    data = _mapping(data, key)
    kind = _choice(data.get('kind'), f'{key}.kind', FAULT_KINDS)
    needs = {'push': ('agent', 'force', 'duration'), 'wrench_nan': ('agent', 'duration'),
             'sensor_dropout': ('agent', 'duration'), 'leader_crash': (), 'object_mass': ('mass',)}[kind]
    _check_keys(data, ('t', 'kind', *needs), key)
    for k in ('t', *needs):
        if k not in data:
            raise ScenarioError(f'{key}.{k}', f'required for a {kind} fault')
    fields: dict[str, Any] = {'kind': kind, 't_s': _number(data['t'], f'{key}.t', non_negative=True)}
    if 'agent' in needs:
        fields['agent'] = _choice(data['agent'], f'{key}.agent', AGENTS)
        if fields['agent'] == 'leader' and leader_kind != 'robot':
            raise ScenarioError(f'{key}.agent', 'this scenario has no leader robot')
    if 'duration' in needs:
        fields['duration_s'] = _number(data['duration'], f'{key}.duration', positive=True)
    if 'force' in needs:
        force = data['force']
        if not isinstance(force, list | tuple) or len(force) != 3:
            raise ScenarioError(f'{key}.force', f'expected [fx, fy, fz] in N, got {force!r}')
        fields['force_n'] = tuple(_number(v, f'{key}.force[{i}]') for i, v in enumerate(force))
    if 'mass' in needs:
        fields['mass_kg'] = _number(data['mass'], f'{key}.mass', positive=True)
    if kind == 'leader_crash' and leader_kind != 'robot':
        raise ScenarioError(f'{key}.kind', 'leader_crash needs a leader robot')
    return FaultSpec(**fields)


def _validate_admittance_overrides(overrides: Mapping[str, Any]) -> None:
    """The follower's own parameter class validates its overrides; errors are renamed to scenario keys."""
    from coop_control.admittance import AdmittanceParams

    try:
        AdmittanceParams.from_dict(overrides)
    except ParameterError as exc:
        reverse = {'stiffness_npm': 'stiffness', 'damping_nspm': 'damping', 'mass_kg': 'mass'}
        field = exc.key.split('[')[0]
        raise ScenarioError(f'follower.{reverse.get(field, field)}', str(exc).split(': ', 1)[-1]) from None


def parse_scenario(data: Any, source: str = '<mapping>') -> Scenario:
    """Validate a scenario mapping; every error is a :class:`ScenarioError` naming the dotted key."""
    data = _mapping(data, '')
    _check_keys(data, ('name', 'object', 'duration', 'leader', 'obstacles', 'follower', 'sensors', 'seed', 'faults'),
                '')
    for required in ('name', 'duration', 'leader'):
        if required not in data:
            raise ScenarioError(required, 'required key is missing')
    name = data['name']
    if not isinstance(name, str) or not name:
        raise ScenarioError('name', f'expected a non-empty string, got {name!r}')

    obj = _mapping(data.get('object', {}), 'object')
    _check_keys(obj, ('kind', 'mass', 'grasp'), 'object')
    object_spec = ObjectSpec(
        kind=_choice(obj.get('kind', 'table'), 'object.kind', OBJECT_KINDS),
        mass_kg=_number(obj.get('mass', 10.0), 'object.mass', positive=True),
        grasp=_choice(obj.get('grasp', 'side_by_side'), 'object.grasp', GRASPS),
    )
    if object_spec.grasp == 'one_handle' and object_spec.kind != 'bar':
        raise ScenarioError('object.grasp', 'one_handle needs object.kind: bar (its handles are vertical)')

    leader = _mapping(data['leader'], 'leader')
    _check_keys(leader, ('kind', 'velocity_profile', 'lift_profile', 'human'), 'leader')
    if 'velocity_profile' not in leader:
        raise ScenarioError('leader.velocity_profile', 'required key is missing')
    kind = _choice(leader.get('kind', 'robot'), 'leader.kind', LEADER_KINDS)
    human = _mapping(leader.get('human', {}) or {}, 'leader.human')
    if human and kind != 'human':
        raise ScenarioError('leader.human', "only meaningful with leader.kind: human")
    human_keys = ('stiffness', 'damping', 'rotational_stiffness', 'rotational_damping', 'release')
    _check_keys(human, human_keys, 'leader.human')
    defaults = HumanHandsSpec()
    human_spec = HumanHandsSpec(**{
        f.name: _number(human[key], f'leader.human.{key}', positive=True) if key in human else getattr(defaults, f.name)
        for key, f in zip(human_keys, dataclasses.fields(HumanHandsSpec), strict=True)
    })
    leader_spec = LeaderSpec(
        kind=kind,
        velocity_profile=_rows(leader['velocity_profile'], 'leader.velocity_profile', 4),
        lift_profile=_rows(leader['lift_profile'], 'leader.lift_profile', 2) if 'lift_profile' in leader else (),
        human=human_spec,
    )

    obstacles = data.get('obstacles', []) or []
    if not isinstance(obstacles, list):
        raise ScenarioError('obstacles', f'expected a list, got {obstacles!r}')
    obstacle_specs = tuple(_parse_obstacle(o, f'obstacles[{i}]') for i, o in enumerate(obstacles))

    follower = _mapping(data.get('follower', {}) or {}, 'follower')
    _check_keys(follower, ('stiffness', 'damping', 'mass'), 'follower')
    renamed = {{'stiffness': 'stiffness_npm', 'damping': 'damping_nspm', 'mass': 'mass_kg'}[k]: v
               for k, v in follower.items()}
    if renamed:
        _validate_admittance_overrides(renamed)

    sensors = _mapping(data.get('sensors', {}) or {}, 'sensors')
    _check_keys(sensors, ('force_noise_std', 'torque_noise_std'), 'sensors')
    sensor_spec = SensorSpec(
        force_noise_std_n=_number(sensors.get('force_noise_std', 0.5), 'sensors.force_noise_std', non_negative=True),
        torque_noise_std_nm=_number(sensors.get('torque_noise_std', 0.05), 'sensors.torque_noise_std',
                                    non_negative=True),
    )
    faults = data.get('faults', []) or []
    if not isinstance(faults, list):
        raise ScenarioError('faults', f'expected a list, got {faults!r}')
    fault_specs = tuple(_parse_fault(f, f'faults[{i}]', leader_spec.kind) for i, f in enumerate(faults))
    seed = data.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ScenarioError('seed', f'expected an integer, got {seed!r}')
    return Scenario(
        name=name,
        duration_s=_number(data['duration'], 'duration', positive=True),
        object=object_spec,
        leader=leader_spec,
        obstacles=obstacle_specs,
        follower_admittance=renamed,
        sensors=sensor_spec,
        seed=seed,
        source=source,
        faults=fault_specs,
    )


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
        raise ScenarioError(exc.key, f'{path}: {str(exc).split(": ", 1)[-1]}') from None


def bundled_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob('*.yaml'))
