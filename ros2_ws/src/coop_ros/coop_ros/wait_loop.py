"""WaitLoop: the subscriptions of some nodes served from one wait set, without an executor.

rclpy's ``SingleThreadedExecutor`` rebuilds its wait set from every entity of its nodes on each spin, and
runs each callback as a task through its generator machinery (about 0.7 ms of executor work per callback on
a loaded 2-core machine). The control path of the sim and of the agents needs none of that: subscriptions
only (no timers, services or futures). This loop waits on those subscriptions and on rclpy's SIGINT guard
condition, then takes every queued message in one call, one of each ready subscription per round in the
order they were created, and calls its callback (with the message info when the callback takes two
arguments, as rclpy does). It uses the wait set rclpy itself uses in ``rclpy.wait_for_message``.

rclpy's experimental ``EventsExecutor`` (rclpy 7.1.5 here) is not used: spinning it in one thread starves
the process's other Python threads (it holds the interpreter while it waits, one core busy), and the
agents it ran never answered the sim's first tick.
"""

from __future__ import annotations

import inspect
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.utilities import timeout_sec_to_nsec


def _binds(callback, n_args: int) -> bool:
    """Whether ``callback`` takes ``n_args`` positional arguments (rclpy's rule: one, else message and info)."""
    try:
        inspect.signature(callback).bind(*([None] * n_args))
    except TypeError:
        return False
    return True


class WaitLoop:
    """Serves the subscriptions of ``nodes`` (those existing when it is made; :meth:`refresh` takes new ones).

    ``idle_s`` accumulates the wall time spent blocked in the wait (what the ROS bench reports as idle).
    """

    def __init__(self, *nodes):
        self.nodes = nodes
        self.context = nodes[0].context
        self._sigint = SignalHandlerGuardCondition(self.context)
        self.idle_s = 0.0
        self.refresh()

    def refresh(self) -> None:
        """Take the nodes' current subscriptions (after one was created or destroyed)."""
        self._subs = [s for n in self.nodes for s in n.subscriptions]
        self._with_info = [not _binds(s.callback, 1) for s in self._subs]
        with self.context.handle:
            self._wait_set = _rclpy.WaitSet(len(self._subs), 1, 0, 0, 0, 0, self.context.handle)

    def spin_once(self, timeout_s: float | None = None) -> int:
        """Wait up to ``timeout_s`` (None: until something arrives) and run every ready callback; how many ran."""
        ws = self._wait_set
        ws.clear_entities()
        for sub in self._subs:
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self._sigint.handle)
        t0 = time.perf_counter()
        ws.wait(timeout_sec_to_nsec(timeout_s))
        self.idle_s += time.perf_counter() - t0
        ready = ws.get_ready_entities('subscription')
        if not ready:
            return 0
        ran = 0
        # one message of each ready subscription per round, rounds until all are drained: a backlog comes out
        # interleaved about as it arrived (a recorder's /clock does not run ahead of the messages it stamps)
        pending = [(sub, info) for sub, info in zip(self._subs, self._with_info, strict=True)
                   if sub.handle.pointer in ready]
        while pending:
            still = []
            for sub, with_info in pending:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    continue
                if with_info:
                    sub.callback(*taken)
                else:
                    sub.callback(taken[0])
                ran += 1
                still.append((sub, with_info))
            pending = still
        return ran

    def destroy(self) -> None:
        self._sigint.destroy()
