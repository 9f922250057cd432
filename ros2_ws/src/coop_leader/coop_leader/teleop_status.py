"""The teleop screen's live status line, ROS-free: what the run being driven is doing.

Fed with the messages the teleop node subscribes to (read by attribute only, so nothing here imports ROS):
``/clock`` (sim time, and with the wall clock the real-time factor), each robot's ``gait_state`` (its
``status``, :mod:`coop_control.carrier_role` ``STATUS_*``) and ``/object/pose`` (the object's planar speed).
A robot is fallen when the sim says so: it ends a run on a fall, and the run's ``metrics.json``
(:meth:`RunStatus.take_metrics`) says who fell once the clock has stopped; a robot that falls while the
run goes on (a crashed leader) stops publishing its gait state and shows as silent. A line reads, e.g.::

    sim 12.30 s  RTF 0.97 | leader walking | follower holding | object 0.098 m/s
"""

from __future__ import annotations

import collections
import math

from coop_control.carrier_role import STATUS_FALLBACK, STATUS_HOLD, STATUS_LET_GO, STATUS_OK

STATE_NAMES = {STATUS_OK: 'walking', STATUS_FALLBACK: 'walking (fallback)', STATUS_HOLD: 'holding',
               STATUS_LET_GO: 'let go'}
RTF_WINDOW_S = 2.0          # wall seconds the real-time factor is measured over
SPEED_WINDOW_S = 1.2        # sim seconds the object's speed is averaged over (one gait cycle: through the sway)
SILENT_S = 1.0              # an agent whose last gait state is this much older than the clock is silent
STOPPED_S = 2.0             # no /clock for this many wall seconds: the sim has stopped


def stamp_s(msg) -> float:
    """A message header's stamp in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


class RunStatus:
    """The latest of each stream, and :meth:`line` to show it; wall times are ``time.monotonic`` seconds."""

    def __init__(self, agents: tuple[str, ...] = ('leader', 'follower')):
        self.agents = agents
        self.clock: collections.deque[tuple[float, float]] = collections.deque()    # (wall, sim) samples
        self.gait: dict[str, tuple[float, int]] = {}                                  # agent -> (stamp, status)
        self.fell: dict[str, bool] = {}
        self.object: collections.deque[tuple[float, float, float]] = collections.deque()  # (stamp, x, y)
        self.end_reason: str | None = None

    def take_metrics(self, metrics: dict) -> None:
        """The sim's ``metrics.json`` at the end of the run: how it ended, who fell."""
        self.end_reason = str(metrics.get('end_reason', 'ended'))
        for agent, fell in (metrics.get('fallen') or {}).items():
            self.fell[agent] = self.fell.get(agent, False) or bool(fell)

    def take_clock(self, msg, wall_s: float) -> None:
        t = msg.clock.sec + 1e-9 * msg.clock.nanosec
        if self.clock and t < self.clock[-1][1]:
            self.clock.clear()                     # the clock went back: a new run
        self.clock.append((wall_s, t))
        while len(self.clock) > 2 and wall_s - self.clock[1][0] > RTF_WINDOW_S:
            self.clock.popleft()

    def take_gait_state(self, agent: str, msg) -> None:
        self.gait[agent] = (stamp_s(msg), int(msg.status))

    def take_object_pose(self, msg) -> None:
        t = stamp_s(msg)
        if self.object and t < self.object[-1][0]:
            self.object.clear()
        self.object.append((t, msg.pose.position.x, msg.pose.position.y))
        while len(self.object) > 2 and t - self.object[1][0] > SPEED_WINDOW_S:
            self.object.popleft()

    def sim_time_s(self) -> float | None:
        return self.clock[-1][1] if self.clock else None

    def realtime_factor(self) -> float | None:
        """Sim seconds per wall second over the last ``RTF_WINDOW_S`` of clock messages."""
        if len(self.clock) < 2 or self.clock[-1][0] - self.clock[0][0] < 1e-3:
            return None
        (w0, t0), (w1, t1) = self.clock[0], self.clock[-1]
        return (t1 - t0) / (w1 - w0)

    def object_speed_mps(self) -> float | None:
        if len(self.object) < 2 or self.object[-1][0] - self.object[0][0] < 1e-3:
            return None
        (t0, x0, y0), (t1, x1, y1) = self.object[0], self.object[-1]
        return math.hypot(x1 - x0, y1 - y0) / (t1 - t0)

    def agent_state(self, agent: str) -> str:
        """fallen (the sim's metrics), else its own gait status, 'silent' when its gait states stopped while
        the clock goes on, '-' before any."""
        if self.fell.get(agent):
            return 'fallen'
        if agent not in self.gait:
            return '-'
        stamp, status = self.gait[agent]
        now = self.sim_time_s()
        if now is not None and now - stamp > SILENT_S:
            return 'silent'
        return STATE_NAMES.get(status, f'status {status}')

    def stopped(self, wall_s: float) -> bool:
        """The clock has not moved for ``STOPPED_S``."""
        return bool(self.clock) and wall_s - self.clock[-1][0] > STOPPED_S

    def line(self, wall_s: float) -> str:
        if not self.clock:
            return 'waiting for the sim (/clock)'
        t = self.sim_time_s()
        rtf = self.realtime_factor()
        head = f'sim {t:.2f} s  RTF {rtf:.2f}' if rtf is not None else f'sim {t:.2f} s  RTF -'
        if self.end_reason is not None:
            head = f'run ended at {t:.2f} s ({self.end_reason})'
        elif self.stopped(wall_s):
            head = f'sim stopped at {t:.2f} s'
        parts = [head] + [f'{a} {self.agent_state(a)}' for a in self.agents
                          if a in self.gait or a in self.fell]
        speed = self.object_speed_mps()
        parts.append(f'object {speed:.3f} m/s' if speed is not None else 'object -')
        return ' | '.join(parts)
