"""A teleoperated run is judged by the twists it was sent (integrated), not by the scenario's profile."""

from __future__ import annotations

import numpy as np
import pytest

TURN = (-0.05, 0.0, 0.05)      # what the keyboard asks from t = 1 s: back and turning, where h1 walks straight on


def test_a_teleoperated_run_follows_and_is_judged_by_its_commanded_twists(tmp_path):
    from coop_control.task import reference_path
    from coop_sim.inprocess import inprocess_loop
    from coop_sim.metrics import object_path_rmse_m
    from coop_sim.plots import reference_title
    from coop_sim.scenario import load_scenario

    h1 = load_scenario('h1')

    def keyboard(world, _outputs) -> None:
        if world.time_s >= 1.0 - 1e-9 and world.human.twist is None:
            world.set_human_twist(*TURN)                # as sim_node does on /human/cmd_vel

    loop = inprocess_loop(h1, 4.0, on_tick=keyboard)
    loop.episode.follow_commands('/human/cmd_vel', lambda: loop.world.human.twist)
    metrics = loop.run(tmp_path)
    assert metrics['completed'], metrics['end_reason']
    assert metrics['reference_source'] == '/human/cmd_vel'
    d = np.load(tmp_path / 'timeseries.npz')
    t = d['t']
    switch = int(np.argmax(t >= 1.0 - 1e-9))
    # before the first twist the human follows h1's profile (standing until 1 s), then the twist
    assert d['commanded_velocity'][:switch] == pytest.approx(np.array([h1.velocity_at(ti) for ti in t[:switch]]))
    assert d['commanded_velocity'][switch + 1:] == pytest.approx(np.tile(TURN, (len(t) - switch - 1, 1)))
    expected = reference_path([(0.0, 0.0, 0.0, 0.0), (float(t[switch]), *TURN)], t)
    assert d['reference'] == pytest.approx(expected, abs=1e-9)
    assert d['reference'][-1, 2] == pytest.approx(TURN[2] * (t[-1] - t[switch]), abs=1e-9)   # it turned
    assert metrics['object_path_rmse_m'] == pytest.approx(object_path_rmse_m(t, d['object'][:, :2],
                                                                             loop.episode.reference_task()))
    # the hands followed the twists: against them the path error is small, against h1's straight line larger
    assert metrics['object_path_rmse_m'] < 0.04
    assert object_path_rmse_m(t, d['object'][:, :2], h1) > 2 * metrics['object_path_rmse_m']
    assert 'teleoperated' in reference_title(d, 'h1') and '/human/cmd_vel' in reference_title(d, 'h1')


def test_a_run_without_commands_keeps_the_scenario_reference(tmp_path):
    from coop_sim.inprocess import inprocess_loop
    from coop_sim.scenario import load_scenario

    h1 = load_scenario('h1')
    loop = inprocess_loop(h1, 1.5)
    loop.episode.follow_commands('/human/cmd_vel', lambda: loop.world.human.twist)   # no twist ever arrives
    metrics = loop.run(tmp_path)
    assert metrics['reference_source'] == 'scenario'
    d = np.load(tmp_path / 'timeseries.npz')
    assert d['reference'] == pytest.approx(np.array([h1.reference_pose(ti) for ti in d['t']]))
    assert loop.episode.reference_task() is h1
