"""The one lockstep loop of a scenario run, without ROS; the agents are reached through a transport.

Tick k (sim time t_k = k * period, stamped in integer nanoseconds):

1. the sensors of every agent (wrist wrenches with the scenario's noise, drawn for every agent in
   ``world.agents`` order whatever the faults, so every transport sees the same noise), less the
   agents whose sensors are dropped, NaN wrenches where a fault says so;
2. the faults starting now (:mod:`coop_sim.faults`); a crashed agent's servos hold where its joints are
   and its commands are no longer applied;
3. the transport sends the sensors of tick k to the agents (``coop_sim.sim_node.RosTransport`` publishes
   them), then the episode records the world (it only observes: while the agents compute),
4. and the transport brings back every agent's command of tick k
   (:class:`coop_sim.inprocess.InProcessTransport` calls the role objects, the ROS transport waits for
   stamped commands);
5. the commands are applied (hands let go where a command says so), the episode notes the object twist
   commanded for this period, the physics steps one period;
6. end checks: a fall (a crashed agent's fall lets its hands go and does not end the run), a lost grasp.

With link faults in the scenario (:class:`coop_sim.network.Network`) step 3 sends what each agent's link delivers
this period, and step 5 applies each command at the physics step it arrives at (the servo watchdog first).

The agents are the world's list (``world.agents``): nothing here names a leader or a follower.
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from coop_control.constants import NS_PER_S
from coop_control.sensors import SensorData
from coop_control.wbc import ServoCommand
from coop_sim.coop_world import CoopWorld
from coop_sim.episode import Episode
from coop_sim.faults import FaultEvent, Faults
from coop_sim.network import Network, has_link_faults


@dataclasses.dataclass(frozen=True)
class AgentCommand:
    """An agent's answer to one tick: its servo command, and whether its hands let go of the object."""

    servo: ServoCommand
    open_hands: bool = False
    stamp_ns: int | None = None       # the stamp of the sensors it answers (a tick without sensors: the clock's)


class Transport(Protocol):
    """Carries each tick's sensors to the agents and their commands back."""

    started_wall_s: float | None      # wall time (time.monotonic) the run's clock starts from; None: the loop's start
    stop_reason: str | None           # why :meth:`exchange` stopped the run (None: interrupted)

    def start(self, loop: EpisodeLoop) -> None:
        """Before the first tick."""

    def fault(self, event: FaultEvent) -> None:
        """A fault starts now (before this tick's exchange)."""

    def send(self, k: int, stamp_ns: int, sensors: dict[str, SensorData]) -> None:
        """Tick k's sensors out to the agents (before the episode records the tick); :meth:`exchange` follows."""

    def exchange(self, k: int, stamp_ns: int, sensors: dict[str, SensorData]) -> dict[str, AgentCommand] | None:
        """Tick k's sensors (an agent whose sensors are dropped is absent) out, every agent's latest command back;
        None stops the run."""

    def finish(self) -> dict:
        """After the last tick (also after an error): the transport's own ``metrics.json`` entries."""


def sensor_data(world: CoopWorld, agent: str, wrenches: tuple[np.ndarray, np.ndarray], t_s: float) -> SensorData:
    """What an agent is given: the world's readout of ``agent`` stamped ``t_s``, with these wrist wrenches."""
    left, right = wrenches
    return dataclasses.replace(world.state(agent), t_s=t_s, wrist_force_n=np.array([left[:3], right[:3]]),
                               wrist_torque_nm=np.array([left[3:], right[3:]]))


def stderr_line(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


class EpisodeLoop:
    """One scenario run on ``world`` through ``transport``: the lockstep ticks, the faults, the end checks.

    ``after_apply()`` runs every tick after the commands are applied, before the physics step; ``log`` takes
    the progress and fault lines (None: silent).
    """

    def __init__(self, world: CoopWorld, transport: Transport, duration_s: float | None = None,
                 progress_s: float = 0.0, log: Callable[[str], None] | None = None,
                 after_apply: Callable[[], None] | None = None):
        self.world, self.transport = world, transport
        self.episode = Episode(world)
        self.faults = Faults(world)
        self.duration_s = duration_s if duration_s is not None else world.scenario.duration_s
        self.progress_s, self.log, self.after_apply = progress_s, log, after_apply
        self.crashed: set[str] = set()
        # the agents' impaired links (coop_sim.network), when the scenario has link faults
        self.network = (Network(world.scenario, tuple(world.agents), world.control_period_s, world.timestep_s)
                        if has_link_faults(world.scenario) else None)
        self.physics_ms: list[float] = []       # wall time of each tick's physics step
        self.wall_start_s = time.monotonic()
        self._next_progress_s = progress_s

    @property
    def steps(self) -> int:
        return int(round(self.duration_s / self.world.control_period_s))

    def wall_time_s(self) -> float:
        return time.monotonic() - (self.transport.started_wall_s or self.wall_start_s)

    def run(self, out: pathlib.Path | None = None) -> dict:
        """All ticks (or until an end check or the transport stops it); returns the metrics, saved into ``out``."""
        self.wall_start_s = time.monotonic()
        try:
            self.transport.start(self)
            for k in range(self.steps):
                if not self.tick(k):
                    break
            self.episode.record()
        finally:
            wall_s = self.wall_time_s()
            extra = self.transport.finish()
            if self.network is not None:
                extra['network'] = self.network.metrics()
            metrics = self.episode.metrics(wall_s, **extra)
            if out is not None:
                self.episode.save(out, metrics)
        return metrics

    def sensors(self, t_s: float) -> dict[str, SensorData]:
        """Every agent's sensors now, less the dropped ones; the noise is drawn for every agent, in order."""
        world = self.world
        wrenches = {a: world.noisy_wrist_wrenches(a) for a in world.agents}
        out = {}
        for agent in world.agents:
            fault = self.faults.sensor_fault(agent)
            if fault == 'dropout':
                continue
            if fault == 'nan':
                wrenches[agent] = (np.full(6, np.nan), np.full(6, np.nan))
            out[agent] = sensor_data(world, agent, wrenches[agent], t_s)
        return out

    def tick(self, k: int) -> bool:
        """One control period; False when the run ends now."""
        world, episode = self.world, self.episode
        stamp_ns = int(round(k * world.control_period_s * NS_PER_S))
        sensors = self.sensors(stamp_ns / NS_PER_S)
        for event in self.faults.apply():
            if self.log is not None:
                self.log(f'fault: {event.text()} at t={world.time_s:.2f} s')
            if event.crashes is not None:
                self.crashed.add(event.crashes)
                world.hold_servos(event.crashes)          # its drives hold where the joints are
            self.transport.fault(event)
        if self.network is not None:
            sensors = self.network.deliver(k, stamp_ns, sensors)      # what reaches each agent this period
        self.transport.send(k, stamp_ns, sensors)
        episode.record()
        commands = self.transport.exchange(k, stamp_ns, sensors)
        if commands is None:
            if episode.end_reason == 'completed':
                episode.end_reason = self.transport.stop_reason or 'interrupted'
            return False
        commands = {a: c for a, c in commands.items() if a not in self.crashed}   # a crashed agent's servos hold
        if self.network is None:
            for agent, command in commands.items():
                self._apply(agent, command)
            self._step(world.substeps)
        else:
            self._step_through_network(k, stamp_ns, commands)
        if self.end_checks() is not None:
            return False
        self._report_progress()
        return True

    def _apply(self, agent: str, command: AgentCommand) -> None:
        self.world.apply_command(agent, command.servo)
        if command.open_hands:
            self.world.release_grasp(agent)

    def _step(self, nstep: int, first: bool = True) -> None:
        """``nstep`` physics steps; ``first``: the period's first, after its first commands are applied."""
        if first:
            if self.after_apply is not None:
                self.after_apply()
            self.episode.record_command()
        t0 = time.perf_counter()
        self.world.step(nstep)
        if first:
            self.physics_ms.append(0.0)
        self.physics_ms[-1] += (time.perf_counter() - t0) * 1e3

    def _step_through_network(self, k: int, stamp_ns: int, commands: dict[str, AgentCommand]) -> None:
        """The period with the agents' links between them and their servos: each command applied at the physics
        step it arrives at, the servo hold started where the commands stopped (:class:`coop_sim.network.Network`)."""
        world, network = self.world, self.network
        network.commands_sent(k, stamp_ns, commands)
        arrivals, hold_now = network.arrivals(stamp_ns, world.substeps)
        for agent in hold_now:
            if agent not in self.crashed:
                world.hold_servos(agent)
        done = 0
        for step, agent, command in arrivals:
            if agent in self.crashed:
                continue
            if step > done:
                self._step(step - done, first=done == 0)
                done = step
            self._apply(agent, command)
        self._step(world.substeps - done, first=done == 0)

    def input_age_s(self, agent: str, stamp_ns: int) -> float:
        """How long the agent has been without sensors at ``stamp_ns`` (its link, or a sensor dropout)."""
        if self.network is not None:
            return self.network.input_age_s(agent, stamp_ns)
        return self.faults.dropout_age_s(agent)

    def end_checks(self) -> str | None:
        """After the physics step: the reason the run ends now, else None."""
        world, episode = self.world, self.episode
        crashed = self.faults.crashed_agents()
        falls = episode.update_falls()
        for agent in crashed:
            if falls[agent]:
                world.release_grasp(agent)                # a robot that falls lets go
        reason = episode.fall_ended(crashed)
        if reason is None:
            grasp = world.grasp_status()
            if not grasp.kept:
                world.drop_object()                       # a lost grasp lets go
            reason = episode.grasp_ended(grasp)
        return reason

    def _report_progress(self) -> None:
        t = self.world.time_s
        if self.log is None or not self.progress_s or t + 1e-9 < self._next_progress_s:
            return
        self.log(f'sim t={t:6.2f}/{self.duration_s:.1f} s  realtime factor {t / max(self.wall_time_s(), 1e-9):.2f}')
        self._next_progress_s += self.progress_s
