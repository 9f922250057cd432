"""The human leader's compliant hands in the world (ROS-free) and their scenario keys."""

from __future__ import annotations

import numpy as np
import pytest

from coop_sim.coop_world import CoopWorld
from coop_sim.scenario import ScenarioError, load_scenario, parse_scenario


def _human(**human) -> dict:
    leader = {'kind': 'human', 'velocity_profile': [[0.0, 0.1, 0.0, 0.0]]}
    if human:
        leader['human'] = human
    return {'name': 'h', 'duration': 2.0, 'leader': leader}


def test_human_keys_parse_and_wrong_ones_are_named():
    s = parse_scenario(_human(stiffness=250.0, damping=30.0))
    assert s.leader.human.stiffness_npm == 250.0 and s.leader.human.damping_nspm == 30.0
    with pytest.raises(ScenarioError, match=r'leader\.human\.stifness'):
        parse_scenario(_human(stifness=250.0))
    with pytest.raises(ScenarioError, match=r'leader\.human\.damping'):
        parse_scenario(_human(damping=-1.0))
    robot = _human(stiffness=250.0)
    robot['leader']['kind'] = 'robot'
    with pytest.raises(ScenarioError, match=r'leader\.human'):
        parse_scenario(robot)


@pytest.fixture(scope='module')
def world():
    return CoopWorld(load_scenario('h1'))


def test_only_the_follower_is_a_robot_and_the_object_sits_between_follower_and_human(world):
    assert world.agents == ('follower',)
    pos, _ = world.object_pose()
    follower_hands = np.array([world.data.xpos[h] for h in world.robots['follower'].hand_bodies])
    assert pos[0] == pytest.approx(follower_hands[:, 0].mean() + world.object_half_length_m, abs=1e-6)
    # grasp points mirrored across the object: x = +half length, same heights and sides as the follower's
    assert [p[0] for p in world.human.points] == pytest.approx([0.5, 0.5], abs=1e-6)


def test_springs_pull_the_handles_to_the_target_and_carry_a_quarter_of_the_weight_each(world):
    world.reset()
    d = world.data
    adr = world._object_qpos
    d.qpos[adr] -= 0.02          # the object 2 cm behind where the human wants it
    import mujoco

    mujoco.mj_forward(world.model, d)
    world.human.apply()
    dof = world.model.jnt_dofadr[world.model.body_jntadr[world.object_body]]
    force = d.qfrc_applied[dof:dof + 3]
    k = world.scenario.leader.human.stiffness_npm
    assert force[0] == pytest.approx(2 * k * 0.02, rel=1e-6)
    assert force[2] == pytest.approx(0.5 * world.model.body_mass[world.object_body] * 9.81, rel=1e-6)
    world.reset()


def test_an_input_twist_takes_over_from_the_profile(world):
    world.reset()
    t0 = world.time_s
    world.set_human_twist(0.0, 0.1, 0.0)
    for _ in range(50):
        world.step()
    dt = world.time_s - t0
    assert world.human.pose[:2] == pytest.approx([0.0, 0.1 * (dt - world.timestep_s)], abs=2e-3)
    world.reset()
    assert world.human.twist is None
