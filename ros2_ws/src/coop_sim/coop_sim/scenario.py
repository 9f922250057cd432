"""Scenario files: loading and validation (errors name the key) through :class:`coop_control.params.Params`.

A scenario is a YAML file (``coop_sim/scenarios/*.yaml`` or any path) with the schema of
ARCHITECTURE.md; :func:`load_scenario` accepts a bundled name (``s1``) or a path. The leader's task
(velocity and lift profiles, the reference path) is a :class:`coop_control.task.Task`. An optional
``carriers:`` list (:class:`CarrierSpec`) holds one leader and any number of followers, each with its grasp
and (a follower) its own overrides; without it, the paper's leader and follower (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import dataclasses
import functools
import pathlib
from collections.abc import Mapping
from typing import Any, Self

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE, AdmittanceParams
from coop_control.follower_feel import FollowerFeelParams
from coop_control.follower_planner import FollowerPlannerParams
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
from coop_control.wbc import WbcParams
from coop_sim.objects import (
    DEFAULT_HAND_TARGET_M,
    MIN_STANCE_SPACING_M,
    OBJECT_KINDS,
    OBJECTS,
    CarrierPlacement,
    carrier_names,
    carrier_placement,
    off_object_m,
)

SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / 'scenarios'
SCENARIO_ATTACHMENT = 'scenario.yaml'     # a run's recording carries its scenario file under this name

GRASPS = ('side_by_side', 'one_handle')
LEADER_KINDS = ('robot', 'human')
AGENTS = ('leader', 'follower')         # the two carriers' names; with more followers 'follower' names them all
ROLES = ('leader', 'follower')
FAULT_KINDS = ('push', 'wrench_nan', 'sensor_dropout', 'leader_crash', 'follower_crash', 'follower_blocked',
               'object_mass', 'human_load', 'link_delay', 'link_loss', 'partition')
FAULT_KEYS = {'push': ('agent', 'force', 'duration'), 'wrench_nan': ('agent', 'duration'),
              'sensor_dropout': ('agent', 'duration'), 'leader_crash': (), 'follower_crash': ('agent',),
              'follower_blocked': ('agent', 'duration'), 'object_mass': ('mass',), 'human_load': ('share',),
              'link_delay': ('agent', 'duration', 'latency', 'jitter', 'direction'),
              'link_loss': ('agent', 'duration', 'loss', 'direction'), 'partition': ('agent', 'duration')}
LINK_KINDS = ('link_delay', 'link_loss', 'partition')     # the agent's network link (coop_sim.network)
FOLLOWER_KINDS = ('follower_crash', 'follower_blocked')   # faults of a follower robot (its ``agent``)
INSTANT_KINDS = ('leader_crash', 'follower_crash', 'object_mass', 'human_load')   # in effect from their time on
LINK_DIRECTIONS = ('both', 'sensors', 'commands')         # sensors: sim -> agent; commands: agent -> sim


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
        if self.grasp == 'one_handle' and not OBJECTS[self.kind].vertical_handles:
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

    def known_to_agent(self, agent: str) -> bool:
        """``agent`` maps it: named in ``known_to``, or a follower (``follower_<k>``) and ``follower`` is named."""
        return agent in self.known_to or (agent.startswith('follower_') and 'follower' in self.known_to)


@dataclasses.dataclass(frozen=True)
class FaultSpec(Params):
    """A fault the sim injects at ``t_s``: ``push`` (force on the agent's torso, world frame, for
    ``duration_s``), ``wrench_nan`` (the agent's wrist wrenches become NaN), ``sensor_dropout`` (the agent's
    sensors are not published), ``leader_crash`` (the leader process is killed; its servos hold the last
    command), ``follower_crash`` (the same for the follower ``agent``), ``follower_blocked`` (the follower
    ``agent``'s way is blocked for ``duration_s``: its own footstep planner steps in place, as a healthy follower does
    that meets an obstacle only it knows of or has its feet held; its hands stay compliant), ``object_mass`` (the
    object's mass becomes ``mass_kg``), ``human_load`` (a human leader carries ``share`` of its share of the weight
    from then on, 0..1: it lets the rest go). On the agent's network link
    (:mod:`coop_sim.network`), for ``duration_s``, in ``direction`` (``both``, ``sensors``: sim -> agent,
    ``commands``: agent -> sim): ``link_delay`` (each message ``latency_s`` later, plus a uniform draw in
    +-``jitter_s``), ``link_loss`` (each message lost with probability ``loss``, 0..1) and ``partition`` (every
    message both ways lost)."""

    KEYS = {'t': 't_s', 'kind': 'kind', 'agent': 'agent', 'duration': 'duration_s', 'force': 'force_n',
            'mass': 'mass_kg', 'share': 'share', 'latency': 'latency_s', 'jitter': 'jitter_s', 'loss': 'loss',
            'direction': 'direction'}

    kind: str
    t_s: float
    agent: str = ''
    duration_s: float = 0.0
    force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mass_kg: float = 0.0
    share: float = 1.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    loss: float = 0.0
    direction: str = 'both'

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
        if 'agent' in needs and not self.agent:
            raise ParameterError('agent', 'expected the name of a robot carrier (leader, follower, follower_1, ...)')
        if 'duration' in needs:
            require_positive(self, 'duration_s')
        if 'mass' in needs:
            require_positive(self, 'mass_kg')
        if 'latency' in needs:
            require_non_negative(self, 'latency_s', 'jitter_s')
            if self.jitter_s > self.latency_s:
                raise ParameterError('jitter', f'at most the latency ({self.latency_s} s): a message cannot arrive '
                                               f'before it was sent, got {self.jitter_s}')
        if 'share' in needs and not 0.0 <= self.share <= 1.0:
            raise ParameterError('share', f'expected a fraction in 0..1, got {self.share}')
        if 'loss' in needs and not 0.0 <= self.loss <= 1.0:
            raise ParameterError('loss', f'expected a probability in 0..1, got {self.loss}')
        require_choice(self, 'direction', LINK_DIRECTIONS)

    def on_link(self, direction: str) -> bool:
        """A link fault acting on messages of ``direction`` ('sensors' or 'commands')."""
        return self.kind in LINK_KINDS and (self.kind == 'partition' or self.direction in ('both', direction))

    def started(self, t_s: float) -> bool:
        """``t_s`` is at or past the fault's time (summed simulator time: 3.9999999 means 4.0)."""
        return t_s + 1e-9 >= self.t_s

    def active(self, t_s: float) -> bool:
        """Within [t, t + duration) (instantaneous kinds: from t on)."""
        if self.kind in INSTANT_KINDS:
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
    """The leader of the scenario: a robot or a human (``human``: its hands), its task, and (a robot) how it paces
    the task by what it feels of the follower (``feel``, :class:`coop_control.follower_feel.FollowerFeelParams`)."""

    KEYS = {'kind': 'kind', 'velocity_profile': 'velocity_profile', 'lift_profile': 'lift_profile',
            'human': 'human', 'feel': 'feel'}
    REQUIRED = ('velocity_profile',)

    kind: str = 'robot'
    human: HumanHandsSpec = HumanHandsSpec()
    feel: FollowerFeelParams = FollowerFeelParams()

    def validate(self) -> None:
        super().validate()
        require_choice(self, 'kind', LEADER_KINDS)
        if self.kind != 'human' and self.human != HumanHandsSpec():
            raise ParameterError('human', 'only meaningful with leader.kind: human')
        if self.kind != 'robot' and self.feel != FollowerFeelParams():
            raise ParameterError('feel', 'only meaningful with leader.kind: robot')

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
class GraspSpec(Params):
    """Where a carrier holds the object: an ``edge`` (a table) or a ``handle`` (a bar, a stretcher) of
    :data:`coop_sim.objects.OBJECTS`, and ``at``, the position along it (m from its middle, positive to the
    left of the carrier facing the object)."""

    KEYS = {'edge': 'edge', 'handle': 'handle', 'at': 'at_m'}

    edge: str = ''
    handle: str = ''
    at_m: float = 0.0

    def validate(self) -> None:
        if bool(self.edge) == bool(self.handle):
            raise ParameterError('edge', 'a grasp names exactly one edge or one handle')

    @property
    def side(self) -> str:
        return self.edge or self.handle


@dataclasses.dataclass(frozen=True)
class CarrierSpec(Params):
    """One carrier of a ``carriers:`` list: its role, its grasp, and (a follower) its own parameter overrides:
    ``admittance`` (the keys of the scenario's ``follower``; default: those), ``planner``
    (:class:`coop_control.follower_planner.FollowerPlannerParams`; default: the paper's) and ``wbc`` (some
    :class:`coop_control.wbc.WbcParams` fields set over the weights of its MPC state, e.g. ``{w_hand: 200}``).
    Its obstacle map is the scenario's obstacles whose ``known_to`` names it."""

    KEYS = {'role': 'role', 'grasp': 'grasp', 'admittance': 'admittance', 'planner': 'planner', 'wbc': 'wbc'}
    REQUIRED = ('role', 'grasp')
    OVERRIDES = {'admittance': (AdmittanceParams, FOLLOWER_KEYS), 'planner': (FollowerPlannerParams, None)}

    role: str = 'follower'
    grasp: GraspSpec = GraspSpec(edge='back')
    admittance: AdmittanceParams | None = None
    planner: FollowerPlannerParams | None = None
    wbc: Mapping[str, float] | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, prefix: str = '',
                  keys: Mapping[str, str] | None = None) -> Self:
        """The overrides are parsed with their own classes' keys (errors name ``carriers[i].admittance.<key>``)."""
        if not isinstance(data, Mapping):
            return super().from_dict(data, prefix, keys)
        data, overrides = dict(data), {}
        for key, (params_class, params_keys) in cls.OVERRIDES.items():
            if key in data:
                overrides[key] = params_class.from_dict(data.pop(key), prefix=f'{prefix}.{key}' if prefix else key,
                                                        keys=params_keys)
        if 'wbc' in data:
            overrides['wbc'] = WbcParams.overrides_from_dict(data.pop('wbc'),
                                                             prefix=f'{prefix}.wbc' if prefix else 'wbc')
        carrier = super().from_dict(data, prefix, keys)
        try:
            return dataclasses.replace(carrier, **overrides)
        except ParameterError as exc:
            raise ParameterError(f'{prefix}.{exc.key}' if prefix else exc.key, exc.message) from None

    def validate(self) -> None:
        require_choice(self, 'role', ROLES)
        given = [key for key in ('admittance', 'planner', 'wbc') if getattr(self, key) is not None]
        if self.role == 'leader' and given:
            raise ParameterError(given[0], 'only a follower takes overrides (the leader has its own parameter file)')


@dataclasses.dataclass(frozen=True)
class Scenario(Params):
    """One scenario file. ``follower_admittance``: the follower's gains with the scenario's ``follower``
    overrides (its own parameter file carries them); ``source``: the file it was read from."""

    KEYS = {'name': 'name', 'duration': 'duration_s', 'object': 'object', 'leader': 'leader',
            'obstacles': 'obstacles', 'follower': 'follower_admittance', 'sensors': 'sensors', 'seed': 'seed',
            'faults': 'faults', 'carriers': 'carriers'}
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
    carriers: tuple[CarrierSpec, ...] = ()

    def validate(self) -> None:
        if not self.name:
            raise ParameterError('name', 'expected a non-empty string')
        require_positive(self, 'duration_s')
        self._validate_carriers()
        names = tuple(dict.fromkeys((*self.carrier_names, *AGENTS)))
        for i, o in enumerate(self.obstacles):
            for j, agent in enumerate(o.known_to):
                if agent not in names:
                    raise ParameterError(f'obstacles[{i}].known_to[{j}]', f'expected one of {", ".join(names)}, '
                                                                          f'got {agent!r}')
        robots = self.robot_names
        for i, f in enumerate(self.faults):
            if f.kind == 'leader_crash' and self.leader.kind != 'robot':
                raise ParameterError(f'faults[{i}].kind', 'leader_crash needs a leader robot')
            if f.kind == 'human_load' and self.leader.kind != 'human':
                raise ParameterError(f'faults[{i}].kind', 'human_load needs a human leader (leader.kind: human)')
            if f.kind in FOLLOWER_KINDS and f.agent not in self.follower_names:
                raise ParameterError(f'faults[{i}].agent', f'{f.kind} acts on a follower: expected one of '
                                                           f'{", ".join(self.follower_names)}, got {f.agent!r}')
            if 'agent' in FAULT_KEYS[f.kind] and f.agent not in robots:
                if f.agent == 'leader':
                    raise ParameterError(f'faults[{i}].agent', 'this scenario has no leader robot')
                raise ParameterError(f'faults[{i}].agent', f'expected one of {", ".join(robots)}, got {f.agent!r}')

    def _validate_carriers(self) -> None:
        """One leader (on the front), grasps on the object's sides and clear of each other."""
        if not self.carriers:
            return
        geometry = OBJECTS[self.object.kind]
        leaders = [i for i, c in enumerate(self.carriers) if c.role == 'leader']
        if not leaders:
            raise ParameterError('carriers', 'no leader: exactly one carrier has role: leader')
        if len(leaders) > 1:
            raise ParameterError(f'carriers[{leaders[1]}].role', f'a second leader (carriers[{leaders[0]}] leads)')
        if len(self.carriers) < 2:
            raise ParameterError('carriers', 'a leader and at least one follower')
        one_handle = self.object.grasp == 'one_handle'
        for i, c in enumerate(self.carriers):
            key = f'carriers[{i}].grasp.{geometry.grasp_key}'
            if not getattr(c.grasp, geometry.grasp_key):
                raise ParameterError(f'carriers[{i}].grasp', f'a {geometry.kind} is held at one of its '
                                     f'{geometry.grasp_key}s: grasp.{geometry.grasp_key} ({", ".join(geometry.sides)})')
            if c.grasp.side not in geometry.sides:
                raise ParameterError(key, f'expected one of {", ".join(geometry.sides)}, got {c.grasp.side!r}')
            if c.role == 'leader' and c.grasp.side != 'front':
                raise ParameterError(key, "the leader holds the front: the object frame's x points from the "
                                          'followers to the leader')
            beyond = off_object_m(geometry, c.grasp.side, c.grasp.at_m, one_handle)
            if beyond > 1e-9:
                raise ParameterError(f'carriers[{i}].grasp.at',
                                     f'{c.grasp.at_m} m puts a hand {beyond:.3f} m off the {c.grasp.side} '
                                     f'{geometry.grasp_key} ({2 * geometry.sides[c.grasp.side].half_length_m:.2f} m '
                                     'long)')
        places = self.carrier_placements
        for j in range(len(places)):
            for i in range(j):
                d = float(np.linalg.norm(places[j].stance_xy - places[i].stance_xy))
                if d < MIN_STANCE_SPACING_M:
                    raise ParameterError(f'carriers[{j}].grasp', f'overlaps carriers[{i}]: their stances are '
                                         f'{d:.2f} m apart (at least {MIN_STANCE_SPACING_M} m)')

    @functools.cached_property
    def carrier_placements(self) -> tuple[CarrierPlacement, ...]:
        """Every carrier's hands and stance in the object frame (the robot's hand reach of the g1); without a
        ``carriers:`` list, the two of the paper: the leader at the front, the follower at the back."""
        specs = self.carriers or (CarrierSpec('leader', GraspSpec(**{OBJECTS[self.object.kind].grasp_key: 'front'})),
                                  CarrierSpec('follower', GraspSpec(**{OBJECTS[self.object.kind].grasp_key: 'back'})))
        geometry = OBJECTS[self.object.kind]
        names = carrier_names([c.role for c in specs])
        return tuple(carrier_placement(n, c.role, geometry, c.grasp.side, c.grasp.at_m,
                                       self.object.grasp == 'one_handle', DEFAULT_HAND_TARGET_M)
                     for n, c in zip(names, specs, strict=True))

    @property
    def carrier_names(self) -> tuple[str, ...]:
        """Every carrier's namespace, in the scenario's order (``leader``, ``follower`` or ``follower_1``, ...)."""
        return tuple(p.name for p in self.carrier_placements)

    @property
    def robot_names(self) -> tuple[str, ...]:
        """The carriers that are robots (a human leader is not): the world's agents, the leader first."""
        places = self.carrier_placements
        leader = [p.name for p in places if p.role == 'leader' and self.leader.kind == 'robot']
        return (*leader, *(p.name for p in places if p.role == 'follower'))

    @property
    def follower_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.carrier_placements if p.role == 'follower')

    def placement(self, name: str) -> CarrierPlacement:
        return next(p for p in self.carrier_placements if p.name == name)

    def follower_wbc(self, name: str) -> dict:
        """Follower ``name``'s whole-body QP overrides (its own entry of ``carriers:``; empty: none)."""
        if not self.carriers:
            return {}
        return dict(self.carriers[self.carrier_names.index(name)].wbc or {})

    def follower_overrides(self, name: str) -> tuple[AdmittanceParams, FollowerPlannerParams | None]:
        """Follower ``name``'s admittance (its own overrides, else the scenario's ``follower``) and planner
        overrides (None: the paper's)."""
        if not self.carriers:
            return self.follower_admittance, None
        spec = self.carriers[self.carrier_names.index(name)]
        return spec.admittance or self.follower_admittance, spec.planner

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
        return tuple(o for o in self.obstacles if o.known_to_agent(agent))

    def planner_map(self, agent: str) -> list[dict[str, float]]:
        """``agent``'s own map as its parameter file holds it: ``{x, y, radius_m}``, the circle about each
        footprint (:class:`coop_control.obstacles.Obstacle` fields)."""
        return [{'x': o.x, 'y': o.y, 'radius_m': o.footprint_radius_m} for o in self.obstacles_for(agent)]

    def leader_params(self, stance_distance_m: float, stance_lateral_m: float = 0.0) -> LeaderParams:
        """The leader's own parameter file: the scenario's task, its stance centre in the object frame at t = 0
        (ahead of the object's centre, and to its side), its own map."""
        obstacles = tuple(Obstacle(**o) for o in self.planner_map('leader'))
        return LeaderParams(stance_distance_m, self.leader.task, obstacles, stance_lateral_m, self.leader.feel)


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
