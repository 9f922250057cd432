"""Agent standing after a stop: the stand point follows a foot that came down elsewhere, on fresh measurements of
both soles on the ground only."""

from __future__ import annotations

import numpy as np

from coop_control.agent import Agent, Measurement
from coop_control.robot_model import load_robot

FEET = np.array([[0.0, 0.12, 0.0], [0.0, -0.12, 0.0]])      # left, right soles (world), on the ground at z = 0


def _stopped_agent() -> Agent:
    agent = Agent(load_robot('g1'))
    agent._measured = Measurement(np.array([0.0, 0.0, 0.7]), np.zeros(3), FEET.copy(), np.zeros(2))
    agent._stand_com = np.array([0.0, 0.0, 0.7])
    agent._stand_over_feet(agent._measured)              # where a stop at double support stands
    return agent


def _feet(left_xyz) -> Measurement:
    soles = FEET.copy()
    soles[0] = left_xyz
    return Measurement(np.array([0.0, 0.0, 0.7]), np.zeros(3), soles, np.zeros(2))


def test_a_foot_down_elsewhere_re_centres_the_stand_point_over_the_feet():
    agent = _stopped_agent()
    before = agent._stand_com.copy()
    agent._restand_if_a_foot_moved(_feet([0.0, 0.04, 0.0]), held=False)     # left foot 8 cm inwards
    assert agent.restands == 1
    np.testing.assert_allclose(agent._stand_com[:2] - before[:2], [0.0, -0.04], atol=1e-9)   # half the move
    assert agent._stand_com[2] == before[2]


def test_held_values_an_airborne_sole_or_a_small_move_leave_the_stand_point():
    agent = _stopped_agent()
    before = agent._stand_com.copy()
    agent._restand_if_a_foot_moved(_feet([0.0, 0.04, 0.0]), held=True)      # a dropped stream's old values
    agent._restand_if_a_foot_moved(_feet([0.0, 0.04, 0.02]), held=False)    # the foot still 2 cm up
    agent._restand_if_a_foot_moved(_feet([0.0, 0.105, 0.0]), held=False)    # 1.5 cm: within restand_foot_move_m
    assert agent.restands == 0
    np.testing.assert_array_equal(agent._stand_com, before)


def test_before_any_stop_the_stand_point_is_where_the_first_tick_put_it():
    agent = Agent(load_robot('g1'))
    agent._restand_if_a_foot_moved(_feet([0.0, 0.04, 0.0]), held=False)
    assert agent.restands == 0 and agent._stand_com is None
