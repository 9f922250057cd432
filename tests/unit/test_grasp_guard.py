"""GraspGuard: a carrier lets go when the object pulls far from its rest force for long enough."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.grasp_guard import GraspGuard, GraspGuardParams
from coop_control.params import ParameterError

REST = np.array([[0.0, 0.0, -24.5], [0.0, 0.0, -24.5]])     # a quarter of a 10 kg object's weight per hand


def _feed(guard: GraspGuard, forces: np.ndarray, ticks: int, t0_s: float = 0.0, dt_s: float = 0.01) -> list[bool]:
    return [guard.update(t0_s + k * dt_s, forces, REST) for k in range(ticks)]


def test_carrying_forces_never_release():
    guard = GraspGuard()
    rng = np.random.default_rng(0)
    largest_n = 0.0
    for k in range(1000):                     # up to 12 N of coordination force on a hand
        noise = rng.uniform(-7.0, 7.0, (2, 3))
        largest_n = max(largest_n, float(np.max(np.linalg.norm(noise, axis=1))))
        assert not guard.update(0.01 * k, REST + noise, REST)
    assert 0.0 < largest_n < GraspGuardParams().release_force_n


def test_a_sustained_pull_releases_after_release_after_s_and_stays_released():
    guard = GraspGuard(GraspGuardParams(release_force_n=20.0, release_after_s=0.05))
    pulled = REST + np.array([[0.0, 0.0, 0.0], [-25.0, 0.0, -10.0]])     # one hand dragged down and back
    flags = _feed(guard, pulled, 10)
    assert flags == [False] * 5 + [True] * 5              # released on the 6th tick, 50 ms after the first
    assert 0.01 * flags.index(True) == pytest.approx(0.05)
    assert guard.update(1.0, REST, REST)                  # latched: normal forces afterwards change nothing


def test_the_object_rolling_in_the_hands_while_it_drags_them_releases_before_the_pull_is_large():
    guard = GraspGuard()
    # 14 N apart, 6 N of net pull along the line between the hands (F's y: the partner topples sideways), each < 9 N off
    dragged = REST + np.array([[0.0, 3.0, -7.0], [0.0, 3.0, 7.0]])
    assert np.max(np.linalg.norm(dragged - REST, axis=1)) < GraspGuardParams().release_force_n
    assert _feed(guard, dragged, 10)[-1]
    shared = GraspGuard()                                              # both hands loaded alike: weight sharing
    assert not any(_feed(shared, REST + np.array([[0.0, 0.0, -12.0], [0.0, 0.0, -12.0]]), 50))


def test_a_roll_in_place_is_the_gait_or_a_push_and_does_not_release():
    # a survived 40 N push on a carrier in the closed loop: the roll reaches 15 N for 0.2 s with under 4 N of net pull
    guard = GraspGuard()
    rolled = REST + np.array([[2.0, 1.5, -7.5], [1.0, 0.5, 7.5]])
    assert not any(_feed(guard, rolled, 40))
    assert not guard.released
    # a load put on the object: the same roll, the carriers pulled 12 N towards each other (F's x), 3 N across
    landing = REST + np.array([[6.0, 1.5, -7.5], [6.0, 1.5, 7.5]])
    assert not any(_feed(guard, landing, 40, 0.4))
    dragging = REST + np.array([[1.5, 4.0, -7.5], [0.5, 2.0, 7.5]])     # the same roll, 6 N across: a partner toppling
    assert _feed(guard, dragging, 10, 0.8)[-1]


def test_the_pull_across_is_taken_along_the_hands_line_in_the_world():
    guard = GraspGuard()
    guard.set_grasp(np.array([[0.3, 0.25, 0.8], [0.3, -0.25, 0.8]]))
    across_when_turned = REST + np.array([[-3.0, 0.0, -7.0], [-3.0, 0.0, 7.0]])    # world -x: F's +y once F has turned
    assert not any(_feed(guard, across_when_turned, 20))          # F facing +x: a pull towards the partner
    turned = GraspGuard()
    turned.set_grasp(np.array([[0.3, 0.25, 0.8], [0.3, -0.25, 0.8]]))
    flags = [turned.update(0.01 * k, across_when_turned, REST, frame_yaw_rad=np.pi / 2) for k in range(10)]
    assert flags[-1]


def test_a_load_put_on_the_object_is_carried_on_a_dropped_share_releases():
    guard = GraspGuard()
    f_bar = REST[0, 2]
    heavier = REST + np.array([[0.0, 0.0, 0.6 * f_bar], [0.0, 0.0, 0.6 * f_bar]])   # 6 kg on a 10 kg table
    jolt = REST + np.array([[2.0, 0.0, 0.8 * f_bar], [2.0, 0.0, 0.8 * f_bar]])      # ... as it lands
    assert not any(_feed(guard, jolt, 10) + _feed(guard, heavier, 100, 0.1))
    lighter = REST + np.array([[0.0, 0.0, -0.6 * f_bar], [0.0, 0.0, -0.6 * f_bar]])  # 6 kg taken off
    assert not any(_feed(guard, lighter, 100, 1.1))
    assert _feed(guard, 2.0 * REST, 10, 2.1)[-1]          # the partner's whole share on this robot: it let go


def test_with_both_hands_on_one_handle_the_split_of_the_vertical_load_is_not_a_roll():
    rolled = REST + np.array([[0.0, 3.0, -8.0], [0.0, 3.0, 8.0]])     # 16 N apart, 6 N of net pull across
    stacked = GraspGuard()
    stacked.set_grasp(np.array([[0.3, 0.0, 0.85], [0.3, 0.01, 0.75]]))     # one above the other on a handle
    assert not stacked.watches_roll
    assert not any(_feed(stacked, rolled, 50))
    pulled = REST + np.array([[0.0, 0.0, -50.0], [0.0, 0.0, 0.0]])     # ... a pull still lets go
    assert _feed(stacked, pulled, 10, 0.5)[-1]
    apart = GraspGuard()
    apart.set_grasp(np.array([[0.3, 0.25, 0.8], [0.3, -0.25, 0.8]]))       # side by side on a table's edge
    assert apart.watches_roll
    assert _feed(apart, rolled, 10)[-1]


def test_a_short_jolt_does_not_release():
    guard = GraspGuard()
    jolt = REST + np.array([[0.0, 40.0, 0.0], [0.0, 40.0, 0.0]])
    assert not any(_feed(guard, jolt, 3) + _feed(guard, REST, 3, 0.03) + _feed(guard, jolt, 3, 0.06))


def test_partner_dropping_its_share_doubles_the_load_and_releases():
    guard = GraspGuard()
    assert _feed(guard, 2.0 * REST, 10)[-1]               # the whole weight on this robot's hands


def test_disabled_guard_never_releases_and_bad_params_name_the_key():
    guard = GraspGuard(GraspGuardParams(enabled=False))
    assert not any(_feed(guard, 3.0 * REST, 50))
    with pytest.raises(ParameterError, match='release_force_n'):
        GraspGuardParams.from_dict({'release_force_n': 0.0})
    with pytest.raises(ParameterError, match='release_roll_drag_n'):
        GraspGuardParams.from_dict({'release_roll_drag_n': -1.0})
    with pytest.raises(ParameterError, match='release_load_fraction'):
        GraspGuardParams.from_dict({'release_load_fraction': 0.0})


def test_the_follower_file_sets_the_guard_and_a_bad_value_names_its_key(tmp_path):
    from coop_control.follower_config import load_follower_config

    path = tmp_path / 'follower.yaml'
    path.write_text('grasp_guard: {release_force_n: 30.0, release_after_s: 0.1}\n')
    config = load_follower_config(path)
    assert config.grasp_guard == GraspGuardParams(release_force_n=30.0, release_after_s=0.1)
    assert load_follower_config(None).grasp_guard == GraspGuardParams()
    path.write_text('grasp_guard: {release_roll_force_n: -1.0}\n')
    with pytest.raises(ParameterError, match='grasp_guard.release_roll_force_n'):
        load_follower_config(path)
