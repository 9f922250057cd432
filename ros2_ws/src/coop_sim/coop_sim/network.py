"""Each agent's network link, impaired in the sim's own transport layer (the kernel here has no netem).

The scenario's link faults (``link_delay``, ``link_loss``, ``partition``; :class:`coop_sim.scenario.FaultSpec`)
act per agent and per direction: ``sensors`` (sim -> agent: the agent's sensor bundle) and ``commands``
(agent -> sim: its joint command). Everything is on the sim clock, so a lockstep run, a ``--realtime`` run (the
sim clock paced to the wall clock) and the in-process run see the same link, draw for draw:

- a message sent at t is lost when a partition of its agent is in effect at t, or with the probability of the
  ``link_loss`` faults in effect (one uniform draw per message, from a generator keyed by the scenario's seed,
  the agent, the direction and the message's stamp); otherwise it arrives at t + latency + jitter * u, u uniform
  in [-1, 1] (the ``link_delay`` faults in effect at t, summed);
- sensors: the agent gets, in the control period [t_k, t_k+1) its sensors arrive in, the newest bundle newer
  than any it ticked on (it answers at once: compute takes no sim time); an older or superseded bundle is
  discarded and counted (``sensors_stale``: never used twice, nor after a newer one); a period with nothing new
  for it counts in ``sensor_periods_missed``;
- the agent's control timer: a period in which it got nothing new ends, at the next tick, in a tick on its last
  inputs held (``held_ticks``; ``CarrierRole.tick_without_sensors`` at the time one period after its last tick,
  stamped so: a held input is never taken as new, and the role's stale limit makes it stand after 100 ms); a
  bundle older than that tick is stale, one stamped as it still ticks (the measurement it went without);
- commands: the answer to a bundle stamped t_m leaves at the bundle's arrival, and is applied at the first
  physics step at or after it arrives, if newer than the command applied (``commands_stale`` otherwise);
  ``commands_late``: applied after the period of its sensors ended (t_m + one period);
- the servo watchdog: a period without a new command keeps the last one (``command_held_periods``, at most one
  period), after that the robot's servo hold takes over (:meth:`coop_sim.coop_world.CoopWorld.hold_servos`:
  the present joint positions, stiffly) until a command arrives (``servo_hold_periods``).

Tick 0's messages pass unimpaired (the first exchange is also the processes' start).
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np

from coop_control.constants import NS_PER_S
from coop_control.sensors import SensorData
from coop_sim.scenario import LINK_KINDS, FaultSpec, Scenario

DIRECTIONS = ('sensors', 'commands')
COUNTERS = ('sensors_sent', 'sensors_lost', 'sensors_stale', 'sensor_periods_missed', 'held_ticks', 'commands_sent',
            'commands_lost', 'commands_late', 'commands_stale', 'command_held_periods', 'servo_hold_periods')


def has_link_faults(scenario: Scenario) -> bool:
    return any(f.kind in LINK_KINDS for f in scenario.faults)


@dataclasses.dataclass(frozen=True)
class LinkFate:
    """What happens to one message: lost, or its arrival time (ns)."""

    lost: bool
    arrival_ns: int


class AgentLink:
    """One agent's link: the fate of each message, by the faults in effect when it is sent."""

    def __init__(self, scenario: Scenario, agent: str, agent_index: int):
        self.agent, self.index = agent, agent_index
        self.seed = scenario.seed
        self.faults: dict[str, list[FaultSpec]] = {
            d: [f for f in scenario.faults if f.agent == agent and f.on_link(d)] for d in DIRECTIONS}

    def fate(self, direction: str, stamp_ns: int, sent_ns: int) -> LinkFate:
        """The fate of the ``direction`` message stamped ``stamp_ns`` sent at ``sent_ns`` (both sim time)."""
        t_s = sent_ns / NS_PER_S
        active = [f for f in self.faults[direction] if f.active(t_s)]
        if not active:
            return LinkFate(False, sent_ns)
        if any(f.kind == 'partition' for f in active):
            return LinkFate(True, sent_ns)
        rng = np.random.default_rng([self.seed, self.index, DIRECTIONS.index(direction), stamp_ns])
        u_loss, u_jitter = rng.random(2)
        survive = math.prod(1.0 - f.loss for f in active if f.kind == 'link_loss')
        if u_loss >= survive:
            return LinkFate(True, sent_ns)
        delay_s = sum(f.latency_s + f.jitter_s * (2.0 * u_jitter - 1.0) for f in active if f.kind == 'link_delay')
        return LinkFate(False, sent_ns + int(round(max(delay_s, 0.0) * NS_PER_S)))


class Network:
    """Every agent's link on the sim clock: queues the messages in flight, counts what happened to them.

    Per tick the episode loop calls :meth:`deliver` (tick k's sensors in, what reaches each agent this period out),
    hands those to the transport, gives the answers to :meth:`commands_sent`, starts the servo holds and applies
    the commands at the physics steps :meth:`arrivals` returns.
    """

    def __init__(self, scenario: Scenario, agents: tuple[str, ...], period_s: float, physics_step_s: float):
        self.links = {a: AgentLink(scenario, a, i) for i, a in enumerate(agents)}
        self.period_ns = int(round(period_s * NS_PER_S))
        self.physics_step_ns = int(round(physics_step_s * NS_PER_S))
        self.counts = {a: dict.fromkeys(COUNTERS, 0) for a in agents}
        self._sensors: dict[str, list] = {a: [] for a in agents}      # heap of (arrival, stamp, SensorData)
        self._commands: dict[str, list] = {a: [] for a in agents}     # heap of (arrival, stamp, seq, command)
        self._sensor_stamp = dict.fromkeys(agents, -1)    # the newest bundle each agent got
        self._command_stamp = dict.fromkeys(agents, -1)   # the newest command applied
        self._last_command_ns: dict[str, int | None] = dict.fromkeys(agents, None)   # when it was applied
        self._holding: set[str] = set()
        self._arrived: dict[tuple[str, int], int] = {}    # (agent, bundle stamp) -> when it reached the agent
        self._answered = dict.fromkeys(agents, -1)        # the newest stamp of a command put on the link
        self._last_tick = dict.fromkeys(agents, -1)       # the time (ns) of the agent's last tick, fresh or held
        self._fresh = dict.fromkeys(agents, True)         # it ticked on a new bundle in the last period
        self.held_now: dict[str, int] = {}                # this period: agent -> the time of its held tick (ns)
        self._seq = 0

    def deliver(self, k: int, stamp_ns: int, sensors: dict[str, SensorData]) -> dict[str, SensorData]:
        """Tick k's sensors onto the links; per agent, the newest fresh bundle that arrives in this period. First
        the held ticks of the agents that got nothing new in the last period (:attr:`held_now`)."""
        end_ns = stamp_ns + self.period_ns
        self.held_now = {}
        for agent in self.links:
            if k > 0 and not self._fresh[agent] and self._last_tick[agent] >= 0:
                self._last_tick[agent] += self.period_ns
                self.held_now[agent] = self._last_tick[agent]
                self.counts[agent]['held_ticks'] += 1
        for agent, data in sensors.items():
            c = self.counts[agent]
            c['sensors_sent'] += 1
            fate = LinkFate(False, stamp_ns) if k == 0 else self.links[agent].fate('sensors', stamp_ns, stamp_ns)
            if fate.lost:
                c['sensors_lost'] += 1
            else:
                heapq.heappush(self._sensors[agent], (fate.arrival_ns, stamp_ns, data))
        out = {}
        for agent, queue in self._sensors.items():
            newest = None
            while queue and queue[0][0] < end_ns:
                arrival, stamp, data = heapq.heappop(queue)
                # stale: not newer than the bundle it last ticked on, older than its held tick (a bundle stamped as
                # its held tick still brings the measurement the held tick went without)
                if (stamp <= self._sensor_stamp[agent] or stamp < self._last_tick[agent]
                        or (newest is not None and stamp < newest[1])):
                    self.counts[agent]['sensors_stale'] += 1
                    continue
                if newest is not None:
                    self.counts[agent]['sensors_stale'] += 1       # superseded within the period
                newest = (arrival, stamp, data)
            self._fresh[agent] = newest is not None
            if newest is None:
                if k > 0:
                    self.counts[agent]['sensor_periods_missed'] += 1
                continue
            self._sensor_stamp[agent] = self._last_tick[agent] = newest[1]
            self._arrived[(agent, newest[1])] = newest[0]
            out[agent] = newest[2]
        return out

    def input_age_s(self, agent: str, now_ns: int) -> float:
        """How long ago the newest bundle the agent got was stamped (inf: none yet)."""
        stamp = self._sensor_stamp[agent]
        return math.inf if stamp < 0 else (now_ns - stamp) / NS_PER_S

    def commands_sent(self, k: int, stamp_ns: int, commands: dict) -> None:
        """The agents' answers this period (``AgentCommand`` with ``stamp_ns``; one already put on the link, the
        transport's latest, is skipped; an agent's held tick and its fresh one in one period: the fresh one) onto
        the links: each leaves when its bundle arrived (a held tick: at this tick)."""
        arrived = self._arrived
        for agent, command in commands.items():
            stamp = command.stamp_ns if command.stamp_ns is not None else stamp_ns
            if stamp <= self._answered[agent]:
                continue
            self._answered[agent] = stamp
            sent = arrived.pop((agent, stamp), stamp_ns)
            c = self.counts[agent]
            c['commands_sent'] += 1
            fate = LinkFate(False, sent) if k == 0 else self.links[agent].fate('commands', stamp, sent)
            if fate.lost:
                c['commands_lost'] += 1
                continue
            self._seq += 1
            heapq.heappush(self._commands[agent], (fate.arrival_ns, stamp, self._seq, command))
        self._arrived = {key: v for key, v in arrived.items() if key[1] > stamp_ns - 10 * self.period_ns}

    def arrivals(self, stamp_ns: int, substeps: int) -> tuple[list[tuple[int, str, object]], list[str]]:
        """The period from ``stamp_ns``: the commands to apply, (physics step index 0..substeps-1, agent, command) in
        order (stale ones, older than the command applied, dropped and counted), and the agents whose servo hold
        takes over at its start (the servo watchdog: no new command for two periods)."""
        out = []
        end_ns = stamp_ns + self.period_ns
        previous = dict(self._last_command_ns)
        for agent, queue in self._commands.items():
            while queue:
                arrival, stamp, _, command = queue[0]
                step = max(0, -(-(arrival - stamp_ns) // self.physics_step_ns))    # the first step at or after it
                if arrival >= end_ns or step >= substeps:
                    break
                heapq.heappop(queue)
                if stamp <= self._command_stamp[agent]:
                    self.counts[agent]['commands_stale'] += 1
                    continue
                if arrival > stamp + self.period_ns:
                    self.counts[agent]['commands_late'] += 1
                self._command_stamp[agent] = stamp
                self._last_command_ns[agent] = stamp_ns + step * self.physics_step_ns
                out.append((step, agent, command))
        out.sort(key=lambda x: x[0])
        fresh = {agent for step, agent, _ in out if step == 0}
        hold_now = []
        for agent, last in previous.items():
            if last is None or agent in fresh:
                self._holding.discard(agent)
                continue
            silent_ns = stamp_ns - last
            if silent_ns >= 2 * self.period_ns:
                self.counts[agent]['servo_hold_periods'] += 1
                if agent not in self._holding:
                    self._holding.add(agent)
                    hold_now.append(agent)
            elif silent_ns >= self.period_ns:
                self.counts[agent]['command_held_periods'] += 1
        for _, agent, _ in out:
            self._holding.discard(agent)
        return out, hold_now

    def metrics(self) -> dict:
        """``metrics.json`` ``network``: per agent, the counters."""
        return {a: dict(c) for a, c in self.counts.items()}


@dataclasses.dataclass(frozen=True)
class LinkOption:
    """``--link AGENT:LATENCY_MS:JITTER_MS:LOSS_PCT``: the agent's link impaired both ways for the whole run."""

    agent: str
    latency_ms: float
    jitter_ms: float = 0.0
    loss_pct: float = 0.0

    @classmethod
    def parse(cls, text: str) -> LinkOption:
        """``follower:5:1:1`` (5 ms latency, +-1 ms jitter, 1 % loss); a clear ValueError naming the field."""
        parts = text.split(':')
        if len(parts) not in (2, 3, 4) or not parts[0]:
            raise ValueError(f'--link: expected AGENT:LATENCY_MS[:JITTER_MS[:LOSS_PCT]], got {text!r}')
        values = []
        for name, v in zip(('LATENCY_MS', 'JITTER_MS', 'LOSS_PCT'), parts[1:], strict=False):
            try:
                values.append(float(v))
            except ValueError:
                raise ValueError(f'--link {text}: {name} must be a number, got {v!r}') from None
            if not math.isfinite(values[-1]) or values[-1] < 0:
                raise ValueError(f'--link {text}: {name} must be a non-negative number, got {v!r}')
        return cls(parts[0], *values)

    def fault_entries(self, duration_s: float) -> list[dict]:
        """The scenario ``faults:`` entries of this link (validated with the scenario)."""
        entries = []
        if self.latency_ms or self.jitter_ms:
            entries.append({'kind': 'link_delay', 't': 0.0, 'agent': self.agent, 'duration': duration_s,
                            'latency': self.latency_ms / 1e3, 'jitter': self.jitter_ms / 1e3, 'direction': 'both'})
        if self.loss_pct:
            entries.append({'kind': 'link_loss', 't': 0.0, 'agent': self.agent, 'duration': duration_s,
                            'loss': self.loss_pct / 100.0, 'direction': 'both'})
        return entries


def scenario_with_links(scenario: Scenario, links: list[LinkOption], out_path=None) -> Scenario:
    """``scenario`` with the links' faults added to its ``faults:`` (validated: a bad agent or value is a
    :class:`coop_sim.scenario.ScenarioError` naming the key); written to ``out_path`` when given (the file the
    sim node then reads)."""
    import pathlib

    import yaml

    from coop_sim.scenario import ScenarioError, parse_scenario, read_yaml, scenario_path

    if not links:
        return scenario
    data = read_yaml(scenario_path(scenario.source), ScenarioError)
    data['faults'] = list(data.get('faults') or []) + [e for link in links for e in
                                                         link.fault_entries(scenario.duration_s + 3600.0)]
    source = str(out_path) if out_path is not None else scenario.source
    result = parse_scenario(data, source)
    if out_path is not None:
        pathlib.Path(out_path).write_text(yaml.safe_dump(data, sort_keys=False))
    return result


def add_link_argument(parser) -> None:
    """``--link AGENT:LATENCY_MS[:JITTER_MS[:LOSS_PCT]]`` (repeatable) on a run script."""
    parser.add_argument('--link', action='append', default=[], metavar='AGENT:LATENCY_MS[:JITTER_MS[:LOSS_PCT]]',
                        help="impair AGENT's network link both ways for the whole run (e.g. follower:5:1:1: 5 ms "
                             'one-way latency, +-1 ms jitter, 1 %% loss; coop_sim.network); repeatable. The same as '
                             "link_delay / link_loss entries in the scenario's faults: list")
