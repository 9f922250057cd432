"""The world's ground truth of a robot's soles: a G1 standing still under its own controller has its contact ZMP
between its feet at the ground projection of its CoM (static balance), and the soles carry its weight."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.agent import Agent
from coop_control.constants import GRAVITY_MPS2
from coop_control.robot_model import load_robot
from coop_sim.metrics import contact_zmp_xy
from coop_sim.world import RobotPlacement, World


def test_standing_robot_contact_zmp_is_between_the_feet_under_its_com():
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot, x_m=0.4, y_m=-0.3, yaw_rad=0.5)])
    agent = Agent(robot)
    for _ in range(150):
        s = world.state('r0')
        world.apply_command('r0', agent.tick(s).command)
        world.step()
    wrenches = world.foot_contact_wrenches('r0')
    assert wrenches[:, 2].sum() == pytest.approx(robot.mass_kg * GRAVITY_MPS2, rel=0.02)
    assert np.all(wrenches[:, 2] > 0.3 * robot.mass_kg * GRAVITY_MPS2)       # both feet carry weight
    zmp = contact_zmp_xy(wrenches)
    com = world.com_m('r0')
    assert np.linalg.norm(zmp - com[:2]) < 0.005, (zmp, com)
    left, right = (np.asarray(agent.footsteps_now(0.0)[k].position) for k in (0, 1))
    along = np.dot(zmp - right, left - right) / np.dot(left - right, left - right)
    assert 0.3 < along < 0.7, along
