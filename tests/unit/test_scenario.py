"""Scenario files: bundled ones validate, bad keys are named, the reference path is the exact integral."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from coop_control.task import reference_pose, velocity_at
from coop_sim.scenario import ScenarioError, bundled_scenarios, load_scenario, parse_scenario

MINIMAL = {'name': 't', 'duration': 5.0, 'leader': {'velocity_profile': [[0.0, 0.1, 0.0, 0.0]]}}


def _with(**changes):
    data = yaml.safe_load(yaml.safe_dump(MINIMAL))
    data.update(changes)
    return data


@pytest.mark.parametrize('name', bundled_scenarios())
def test_bundled_scenarios_load(name):
    scenario = load_scenario(name)
    assert scenario.duration_s > 0
    assert scenario.leader.velocity_profile[0][0] == 0.0


def test_s1_is_the_papers_simulation_1():
    s1 = load_scenario('s1')
    assert [round(s1.velocity_at(t)[0], 3) for t in (1.0, 11.0, 21.0)] == [0.05, 0.10, 0.05]
    assert s1.duration_s == 30.0 and s1.object.kind == 'table' and s1.object.mass_kg == 10.0
    # 10 s at 0.05 + 10 s at 0.10 + 10 s at 0.05 m/s
    assert s1.reference_pose(30.0) == pytest.approx([2.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ('data', 'key'),
    [
        (_with(colour='red'), 'colour'),
        (_with(object={'kind': 'table', 'weight': 3}), 'object.weight'),
        (_with(object={'kind': 'sofa'}), 'object.kind'),
        (_with(duration=-1.0), 'duration'),
        (_with(leader={'velocity_profile': [[0.0, 0.1, 0.0]]}), 'leader.velocity_profile[0]'),
        (_with(leader={'velocity_profile': [[1.0, 0.1, 0, 0], [0.5, 0, 0, 0]]}), 'leader.velocity_profile'),
        (_with(leader={'velocity_profile': [[0.0, 'fast', 0, 0]]}), 'leader.velocity_profile[0][1]'),
        (_with(leader={'speed': 1, 'velocity_profile': [[0, 0, 0, 0]]}), 'leader.speed'),
        (_with(obstacles=[{'kind': 'cylinder', 'x': 1, 'y': 0, 'radius': 0.1}]), 'obstacles[0].height'),
        (_with(obstacles=[{'kind': 'box', 'x': 1, 'y': 0, 'size': [1, 1]}]), 'obstacles[0].size'),
        (_with(obstacles=[{'kind': 'cylinder', 'x': 1, 'y': 0, 'radius': 0.1, 'height': 1, 'known_to': ['bob']}]),
         'obstacles[0].known_to[0]'),
        (_with(follower={'stiffness': [20, -20, 100]}), 'follower.stiffness'),
        (_with(follower={'spring': 3}), 'follower.spring'),
        (_with(seed=1.5), 'seed'),
    ],
)
def test_bad_scenarios_name_the_key(data, key):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.key == key
    assert str(info.value).startswith(key)


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ScenarioError, match='no such file'):
        load_scenario(tmp_path / 'absent.yaml')
    with pytest.raises(ScenarioError, match='no scenario named'):
        load_scenario('s99_nonexistent')


def test_reference_path_integrates_arcs_exactly():
    # A quarter circle of radius r: v = r * w for pi / (2 w) seconds.
    r, w = 2.0, 0.1
    profile = [[0.0, r * w, 0.0, w]]
    end = reference_pose(profile, math.pi / (2 * w))
    assert end == pytest.approx([r, r, math.pi / 2], abs=1e-9)
    # A sideways segment after a 90 degree turn moves along -x of the world.
    profile = [[0.0, 0.0, 0.0, 0.5], [math.pi, 0.0, 0.1, 0.0]]
    start = reference_pose(profile, math.pi)
    later = reference_pose(profile, math.pi + 10.0)
    assert later - start == pytest.approx([-1.0, 0.0, 0.0], abs=1e-9)


def test_reference_path_matches_fine_numerical_integration():
    profile = [[0.0, 0.1, 0.0, 0.0], [3.0, 0.08, 0.03, 0.12], [7.0, 0.0, -0.05, -0.1]]
    dt, x, y, yaw = 1e-4, 0.0, 0.0, 0.0
    for k in range(int(10.0 / dt)):
        vx, vy, wz = velocity_at(profile, (k + 0.5) * dt)
        ym = yaw + 0.5 * wz * dt
        x += (math.cos(ym) * vx - math.sin(ym) * vy) * dt
        y += (math.sin(ym) * vx + math.cos(ym) * vy) * dt
        yaw += wz * dt
    assert reference_pose(profile, 10.0) == pytest.approx(np.array([x, y, yaw]), abs=1e-6)


def test_reference_path_at_many_times_is_the_pose_at_each():
    """One pass over a long profile (a recorded teleop command) for times in any order, before, at and
    between its rows."""
    from coop_control.task import reference_path

    rng = np.random.default_rng(0)
    profile = [[0.5 * k, *rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.2, 0.2)] for k in range(1, 200)]
    times = np.concatenate([[0.0, 0.2, 0.5, 0.5, 37.25, 120.0], rng.uniform(0.0, 110.0, 50)])
    rng.shuffle(times)
    path = reference_path(profile, times)
    for t, pose in zip(times, path, strict=True):
        expected = (0.0, 0.0, 0.0)      # each row's twist from its start to the next row's, one segment after another
        for k, (t0, vx, vy, wz) in enumerate(profile):
            t1 = min(t, profile[k + 1][0] if k + 1 < len(profile) else math.inf)
            if t1 <= t0:
                break
            expected = _compose(expected, reference_pose([[0.0, vx, vy, wz]], t1 - t0))
        assert pose == pytest.approx(expected, abs=1e-9)


def _compose(a, b):
    """Pose b (relative to frame a) in the world."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def test_the_leader_file_holds_the_task_the_stance_and_its_own_map(tmp_path):
    from coop_control.task import LeaderParams

    s2 = load_scenario('s2')
    path = tmp_path / 'leader.yaml'
    s2.leader_params(0.7).to_yaml(path)
    leader = LeaderParams.from_yaml(path)
    assert leader == s2.leader_params(0.7)
    assert leader.stance_distance_m == 0.7
    assert [leader.task.velocity_at(t) for t in (5.0, 15.0, 35.0)] == [s2.velocity_at(t) for t in (5.0, 15.0, 35.0)]
    mapped = s2.obstacles_for('leader')
    assert [(o.x, o.y, o.footprint_radius_m) for o in leader.obstacles] == [
        (o.x, o.y, o.footprint_radius_m) for o in mapped]
    assert mapped[0].kind == 'box' and mapped[0].footprint_radius_m == pytest.approx(0.5 * math.hypot(0.4, 0.6))
    assert not load_scenario('s4').leader_params(0.7).obstacles       # s4's obstacles are nobody's or the follower's
