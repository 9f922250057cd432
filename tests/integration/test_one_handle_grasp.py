"""The bar held by one vertical handle (paper Sim. 3): both hands at one point, the degenerate transportation axis."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.follower_planner import FollowerPlannerParams
from coop_sim.coop_world import CoopWorld
from coop_sim.inprocess import run_inprocess
from coop_sim.scenario import ScenarioError, load_scenario, parse_scenario


def test_one_handle_needs_a_bar():
    with pytest.raises(ScenarioError, match=r'object\.grasp'):
        parse_scenario({'name': 'x', 'duration': 1.0, 'object': {'kind': 'table', 'grasp': 'one_handle'},
                        'leader': {'velocity_profile': [[0, 0, 0, 0]]}})
    with pytest.raises(ScenarioError, match=r'object\.grasp'):
        parse_scenario({'name': 'x', 'duration': 1.0, 'object': {'kind': 'bar', 'grasp': 'pinch'},
                        'leader': {'velocity_profile': [[0, 0, 0, 0]]}})


def test_both_hands_of_each_robot_hold_one_point_one_above_the_other():
    world = CoopWorld(load_scenario('s3'))
    for agent in world.agents:
        hands = np.array([world.data.xpos[b] for b in world.robots[agent].hand_bodies])
        assert np.linalg.norm(hands[0, :2] - hands[1, :2]) < 0.005, agent
        assert hands[0, 2] - hands[1, 2] == pytest.approx(0.08, abs=0.005)


def test_the_follower_measures_its_grasp_and_uses_the_degenerate_axis():
    roles = {}
    m = run_inprocess(load_scenario('s3'), 3.0, configure=roles.update)
    assert m['completed'], m['end_reason']
    r_ref = roles['follower'].r_ref_local            # where the hands were when the grasp closed, in F
    assert np.linalg.norm(r_ref[0, :2] - r_ref[1, :2]) < FollowerPlannerParams().degenerate_epsilon_m
    assert r_ref[0, 0] == pytest.approx(0.22, abs=0.01) and abs(r_ref[0, 1]) < 0.01
    assert m['follower_base_displacement_m'][0] > 0.05


def test_the_follower_turns_smoothly_into_the_curve():
    """5 s straight and 7 s of the 0.06 rad/s curve: the step rotation stays well inside its limit (the
    two admittances on one handle drift apart, which must not switch the axis to the regular case) and
    the follower turns left with the leader."""
    limit = FollowerPlannerParams().limits.max_step_rotation_rad
    rotations = []

    def on_tick(world, outputs):
        if 'follower' in outputs and outputs['follower'].stepping:
            rotations.append(outputs['follower'].delta_theta)

    m = run_inprocess(load_scenario('s3'), 12.0, on_tick=on_tick)
    assert m['completed'], m['end_reason']
    rotations = np.array(rotations)
    assert len(rotations) > 500
    assert np.max(np.abs(rotations)) < 0.5 * limit, np.max(np.abs(rotations))
    assert np.mean(rotations[-300:]) > 0.01          # the last 3 s: turning left, a few centiradians a step
