"""The wall-time parts of one node's control ticks, for the ROS bench (``scripts/bench.sh --ros``).

Parts, in ms per tick: ``publish`` (time inside ``publish`` calls), ``latency`` (from a control message's
publish, its DDS source timestamp, to its callback: transport plus waiting for the loop), ``conversion``
(messages <-> arrays), ``control`` (the computation: an agent's role tick, the sim's physics and episode
bookkeeping) and ``idle`` (blocked waiting for the next message). Saved raw (one array per part, ``.npz``);
:mod:`coop_sim.timing_bench` makes the percentiles.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np

PARTS = ('publish', 'latency', 'conversion', 'control', 'idle')


class NodeTiming:
    """Samples of each part in ms; a disabled one (no ``--timing`` file) records nothing."""

    def __init__(self, path: pathlib.Path | None = None):
        self.path = path
        self.enabled = path is not None
        self.samples: dict[str, list[float]] = {p: [] for p in PARTS}

    def add(self, part: str, ms: float) -> None:
        if self.enabled:
            self.samples[part].append(ms)

    def add_since(self, part: str, t0_s: float) -> float:
        """Adds ``perf_counter() - t0_s`` (in ms) to ``part``; returns now (the next part's start)."""
        now = time.perf_counter()
        if self.enabled:
            self.samples[part].append((now - t0_s) * 1e3)
        return now

    def add_latency(self, msg_info: dict) -> None:
        """A message's publish (its source timestamp, system clock) to now."""
        if self.enabled:
            self.samples['latency'].append((time.time_ns() - msg_info['source_timestamp']) * 1e-6)

    def save(self) -> None:
        if self.enabled:
            np.savez(self.path, **{p: np.asarray(v, dtype=float) for p, v in self.samples.items()})
