"""The scenario's faults acting on a running episode, without ROS.

:class:`Faults` reads the scenario's fault list against the world's clock: it applies the physical
faults (``push`` on a torso, ``object_mass``) to the world, says which agents' sensors are dropped
or NaN now (``sensor_dropout``, ``wrench_nan``), and reports each fault the tick it starts as a
:class:`FaultEvent`. ``leader_crash`` is an event naming the crashed agent: the episode loop holds
its servos and stops waiting for it, and over ROS the sim publishes the event so the agent's process
stops (:mod:`coop_sim.episode_loop`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coop_sim.coop_world import CoopWorld

CRASH_KINDS = {'leader_crash': 'leader'}     # fault kind -> the agent it stops


@dataclasses.dataclass(frozen=True)
class FaultEvent:
    """A fault that starts now: its kind, the agent it acts on ('' for the object), the sim time."""

    kind: str
    agent: str
    t_s: float

    @property
    def crashes(self) -> str | None:
        """The agent this event stops (``leader_crash``), else None."""
        return self.agent if self.kind in CRASH_KINDS else None

    def text(self) -> str:
        """One line naming the event: ``kind agent`` (what ``/sim/faults`` carries)."""
        return f'{self.kind} {self.agent}'.strip()


class Faults:
    """The scenario's fault schedule on ``world``: what acts now and what starts now."""

    def __init__(self, world: CoopWorld):
        self.world = world
        self.scenario = world.scenario
        self._started: set[int] = set()

    def apply(self) -> list[FaultEvent]:
        """Apply the physical faults at the current time (pushes, object mass); returns the faults starting now."""
        w = self.world
        t = w.time_s
        events = []
        for i, f in enumerate(self.scenario.faults):
            if i not in self._started and f.started(t):
                self._started.add(i)
                events.append(FaultEvent(f.kind, CRASH_KINDS.get(f.kind, f.agent), t))
        for agent in w.agents:
            pushes = self.scenario.active_faults(t, 'push', agent)
            w.push_torso(agent, np.sum([f.force_n for f in pushes], axis=0) if pushes else np.zeros(3))
        masses = self.scenario.active_faults(t, 'object_mass')
        if masses:
            w.set_object_mass(masses[-1].mass_kg)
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
        return {agent for kind, agent in CRASH_KINDS.items() if self.scenario.active_faults(t, kind)}
