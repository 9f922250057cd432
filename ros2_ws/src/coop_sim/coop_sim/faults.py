"""The scenario's faults acting on a running episode, without ROS.

:class:`Faults` reads the scenario's fault list against the world's clock: it applies the physical faults (``push``
on a torso, ``object_mass``, a human leader's ``human_load``) to the world, says which agents' sensors are dropped
or NaN now (``sensor_dropout``, ``wrench_nan``), and reports each fault the tick it starts as a
:class:`FaultEvent`. ``leader_crash`` and ``follower_crash`` are events naming the crashed agent: the episode loop
holds its servos and stops waiting for it, and over ROS the sim publishes the event so the agent's process stops
(:mod:`coop_sim.episode_loop`). ``follower_blocked`` is an event naming the blocked follower and the sim time its
block ends: in process the role is told (:meth:`coop_control.follower_role.FollowerRole.block`), over ROS the sim
publishes it on that follower's ``fault`` topic (``"follower_blocked <agent> <until_s>"``) and its node tells the
role; nothing of it reaches any other agent.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coop_control.follower_role import BLOCK_KIND
from coop_sim.coop_world import CoopWorld
from coop_sim.scenario import FaultSpec

CRASH_KINDS = ('leader_crash', 'follower_crash')     # the fault kinds that stop an agent's process


def fault_agent(fault: FaultSpec) -> str:
    """The agent a fault acts on: ``leader`` for a ``leader_crash``, else its ``agent`` ('' for the object)."""
    return 'leader' if fault.kind == 'leader_crash' else fault.agent


def crashed_agent(fault: FaultSpec) -> str | None:
    """The agent a crash fault stops, else None."""
    return fault_agent(fault) if fault.kind in CRASH_KINDS else None


@dataclasses.dataclass(frozen=True)
class FaultEvent:
    """A fault that starts now: its kind, the agent it acts on ('' for the object), the sim time; ``until_s``: when
    a ``follower_blocked`` ends (inf for the other kinds)."""

    kind: str
    agent: str
    t_s: float
    until_s: float = float('inf')

    @property
    def crashes(self) -> str | None:
        """The agent this event stops (``leader_crash``, ``follower_crash``), else None."""
        return self.agent if self.kind in CRASH_KINDS else None

    @property
    def blocks(self) -> str | None:
        """The follower this event blocks (``follower_blocked``), else None."""
        return self.agent if self.kind == BLOCK_KIND else None

    def text(self) -> str:
        """One line naming the event: ``kind agent`` (the loop's log line, the crashed agent's ``fault`` topic),
        ``kind agent until_s`` for a block (the blocked follower's ``fault`` topic:
        :func:`coop_control.follower_role.parse_block`)."""
        if self.blocks is not None:
            return f'{self.kind} {self.agent} {self.until_s:.6f}'
        return f'{self.kind} {self.agent}'.strip()


class Faults:
    """The scenario's fault schedule on ``world``: what acts now and what starts now."""

    def __init__(self, world: CoopWorld):
        self.world = world
        self.scenario = world.scenario
        self._started: set[int] = set()

    def apply(self) -> list[FaultEvent]:
        """Apply the physical faults at the current time (pushes, object mass, human load); returns the faults
        starting now."""
        w = self.world
        t = w.time_s
        events = []
        for i, f in enumerate(self.scenario.faults):
            if i not in self._started and f.started(t):
                self._started.add(i)
                until = f.t_s + f.duration_s if f.kind == BLOCK_KIND else float('inf')
                events.append(FaultEvent(f.kind, fault_agent(f), t, until))
        for agent in w.agents:
            pushes = self.scenario.active_faults(t, 'push', agent)
            w.push_torso(agent, np.sum([f.force_n for f in pushes], axis=0) if pushes else np.zeros(3))
        masses = self.scenario.active_faults(t, 'object_mass')
        if masses:
            w.set_object_mass(masses[-1].mass_kg)
        loads = self.scenario.active_faults(t, 'human_load')
        if loads and w.human is not None:
            w.human.load_share = loads[-1].share
        return events

    def sensor_fault(self, agent: str) -> str | None:
        """'dropout' (nothing is published for this agent), 'nan' (NaN wrist wrenches) or None, now."""
        t = self.world.time_s
        if self.scenario.active_faults(t, 'sensor_dropout', agent):
            return 'dropout'
        if self.scenario.active_faults(t, 'wrench_nan', agent):
            return 'nan'
        return None

    def dropout_age_s(self, agent: str) -> float:
        """How long the agent's sensor dropout in progress has lasted (inf when none)."""
        active = self.scenario.active_faults(self.world.time_s, 'sensor_dropout', agent)
        return self.world.time_s - min(f.t_s for f in active) if active else float('inf')

    def crashed_agents(self) -> set[str]:
        """The agents whose crash fault is in effect now."""
        t = self.world.time_s
        return {crashed_agent(f) for kind in CRASH_KINDS for f in self.scenario.active_faults(t, kind)}
