"""The closed loop (every robot on the observer) carries the Monte Carlo runs it used to drop: a 14.8 kg table
(seed 0, run 1: the planned ZMP sat on the 7 cm box's edge and the grasp guards let go at 3 s) and a 5.45 kg table
led at 0.12 m/s (seed 2, run 17: the follower, pulled along, fell at 5 s). AgentParams.closed_loop_zmp_box_x_m."""

from __future__ import annotations

import numpy as np
import pytest

from coop_sim.inprocess import run_inprocess
from coop_sim.montecarlo import random_scenario
from coop_sim.scenario import parse_scenario


def _monte_carlo_scenario(seed: int, run: int):
    rng = np.random.default_rng(seed)          # the batch draws its runs in order from one generator
    data = [random_scenario(rng, i) for i in range(run + 1)][run]
    return parse_scenario(data)


@pytest.mark.slow       # about 20 s each
@pytest.mark.parametrize(('seed', 'run', 'mass_kg'), [(0, 1, 14.81), (2, 17, 5.45)])
def test_the_closed_loop_carries_monte_carlo_runs_it_dropped(seed, run, mass_kg):
    scenario = _monte_carlo_scenario(seed, run)
    assert scenario.object.mass_kg == pytest.approx(mass_kg, abs=0.01)
    m = run_inprocess(scenario, mpc_state='observer')
    assert {a: e['mpc_state'] for a, e in m['agents'].items()} == {'leader': 'observer', 'follower': 'observer'}
    assert m['completed'], m['end_reason']
    assert m['grasp_kept'] and not m['hands_opened_s'], m['hands_opened_s']
    assert not any(m['fallen'].values())
