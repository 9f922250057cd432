"""sim_node --realtime: lockstep ticks paced to the wall clock (coop_sim.sim_node.WallPacer)."""

from __future__ import annotations

import pytest

from coop_sim.sim_node import WallPacer


class FakeClock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


def test_ticks_are_released_one_period_apart_from_the_first():
    clock = FakeClock()
    pacer = WallPacer(0.01, clock=clock)
    assert pacer.release_time(1) == pytest.approx(100.0)          # the first call anchors: runs now
    assert pacer.release_time(2) == pytest.approx(100.01)         # agents were fast: wait for the wall clock
    clock.now_s = 100.015
    assert pacer.release_time(3) == pytest.approx(100.02)
    assert pacer.slip_s == 0.0


def test_a_short_lag_is_caught_up_a_long_one_slips_instead_of_racing():
    clock = FakeClock()
    pacer = WallPacer(0.01, slip_reset_s=0.1, clock=clock)
    pacer.release_time(1)
    clock.now_s = 100.05                                            # 40 ms late at tick 2: catch up
    assert pacer.release_time(2) == pytest.approx(100.01)
    clock.now_s = 100.5                                             # 0.48 s late at tick 3: re-anchor at now
    assert pacer.release_time(3) == pytest.approx(100.5)
    assert pacer.slip_s == pytest.approx(0.48)
    assert pacer.release_time(4) == pytest.approx(100.51)           # and pace from there, no burst
