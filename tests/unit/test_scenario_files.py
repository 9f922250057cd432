"""Every bundled scenario file loads and validates (and says what it is)."""

from __future__ import annotations

import pytest

from coop_sim.scenario import SCENARIO_DIR, bundled_scenarios, load_scenario

BUNDLED = bundled_scenarios()


def test_the_paper_scenarios_are_bundled():
    assert {'s1', 's2', 's3', 's4', 'h1'} <= set(BUNDLED)


@pytest.mark.parametrize('name', BUNDLED)
def test_bundled_scenario_loads_and_validates(name):
    s = load_scenario(name)
    assert s.duration_s > 0
    assert s.leader.velocity_profile[0][0] == 0.0
    text = (SCENARIO_DIR / f'{name}.yaml').read_text()
    assert text.lstrip().startswith('#'), 'a scenario file starts with a comment saying what it is'
    for o in s.obstacles:
        assert o.footprint_radius_m > 0


def test_s2_path_has_lateral_diagonal_and_curved_segments():
    profile = load_scenario('s2').leader.velocity_profile
    kinds = set()
    for _, vx, vy, wz in profile:
        if wz:
            kinds.add('curve')
        elif vx and vy:
            kinds.add('diagonal')
        elif vy:
            kinds.add('lateral')
        elif vx:
            kinds.add('straight')
    assert kinds == {'straight', 'lateral', 'diagonal', 'curve'}
    assert load_scenario('s2').obstacles


def test_s3_is_a_bar_on_a_curve():
    s = load_scenario('s3')
    assert s.object.kind == 'bar'
    assert any(wz for _, _, _, wz in s.leader.velocity_profile)


def test_s4_lifts_a_bar_over_a_protrusion_that_the_unlifted_bar_would_hit():
    from coop_control.robot_model import load_robot

    s = load_scenario('s4')
    assert s.object.kind == 'bar'
    assert s.follower_admittance.stiffness_npm[2] == 10.0
    bar_bottom_m = load_robot('g1').spec.hand_target_m[2] - 0.025
    tallest = max(o.height_m for o in s.obstacles)
    lift = max(h for _, h in s.leader.lift_profile)
    assert tallest > bar_bottom_m, 'without the lift the bar would hit the protrusion'
    assert tallest < bar_bottom_m + lift
    # the follower maps only the low cylinder on its side; the wall is in nobody's footstep map
    follower = s.obstacles_for('follower')
    assert [o.kind for o in follower] == ['cylinder'] and follower[0].x < 0
    assert not s.obstacles_for('leader')
