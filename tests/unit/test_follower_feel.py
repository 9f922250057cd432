"""The leader's feel of its follower (coop_control.follower_feel) on force profiles recorded from real runs.

tests/data/follower_feel_profiles.npz holds what the leader's wrists felt (filtered hand forces, their rest forces,
its task's stance-centre velocity, 100 Hz) in s1 (the whole run), s1 with the follower's way blocked at 4 s for 3 s
and s1 with the follower's process stopped at 4 s, the leader's feel off (it walked on), and the blocked run with
its feel on; recorded by ``scripts/leader_feel_compare.sh --record-profiles tests/data/follower_feel_profiles.npz``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import REPO_ROOT

from coop_control.follower_feel import FOLLOWING, HOLDING, FollowerFeel, FollowerFeelParams, drag_n
from coop_control.grasp_guard import GraspGuardParams
from coop_control.params import ParameterError

PROFILES = REPO_ROOT / 'tests' / 'data' / 'follower_feel_profiles.npz'
FAULT_T, BLOCK_END_T = 4.0, 7.0
ON = FollowerFeelParams(enabled=True)


@pytest.fixture(scope='module')
def profiles():
    with np.load(PROFILES) as data:
        return {k: data[k].astype(float) for k in data.files}


def _replay(profiles, name, params=None):
    """The feel ticked on a profile: times, pace, state and filtered drag of each tick."""
    feel = FollowerFeel(params or ON)
    t, forces, rest, v = (profiles[f'{name}_{k}'] for k in ('t', 'hand_forces', 'rest_forces', 'velocity_xy'))
    pace, state, drag = [], [], []
    for k in range(len(t)):
        pace.append(feel.update(float(t[k]), forces[k], rest, v[k]))
        state.append(feel.state)
        drag.append(feel.drag_n)
    return t, np.array(pace), np.array(state), np.array(drag)


def test_params_are_validated_and_errors_name_the_key():
    with pytest.raises(ParameterError, match='stop_at_n'):
        FollowerFeelParams(slow_from_n=10.0, stop_at_n=9.0)
    with pytest.raises(ParameterError, match='resume_below_n'):
        FollowerFeelParams(resume_below_n=20.0)
    with pytest.raises(ParameterError, match='drag_cutoff_hz'):
        FollowerFeelParams(drag_cutoff_hz=0.0)
    with pytest.raises(ParameterError, match='arm_after_s'):
        FollowerFeelParams(arm_after_s=-1.0)


def test_the_drag_is_the_pull_against_the_direction_of_travel():
    rest = np.array([[0.0, 0.0, -25.0], [0.0, 0.0, -25.0]])
    back = rest + [[-3.0, 1.0, 0.0], [-2.0, -1.0, 5.0]]      # 5 N back along x, the sideways and vertical parts cancel
    assert drag_n(back, rest, np.array([1.0, 0.0])) == pytest.approx(5.0)
    assert drag_n(back, rest, np.array([-1.0, 0.0])) == pytest.approx(-5.0)


def test_a_following_follower_never_slows_the_task(profiles):
    t, pace, state, drag = _replay(profiles, 'normal')
    assert t[-1] > 29.0
    assert (pace == 1.0).all() and (state == FOLLOWING).all()
    armed = t >= t[0] + ON.arm_after_s
    assert drag[armed].max() < ON.slow_from_n       # the margin the thresholds leave


def test_a_blocked_follower_is_felt_and_the_leader_holds_before_its_grasp_guard_would_let_go(profiles):
    t, pace, state, _ = _replay(profiles, 'blocked')
    assert (pace[t < FAULT_T] == 1.0).all()
    held = t[state == HOLDING]
    assert held.size and FAULT_T < held[0] < BLOCK_END_T
    # at that moment no hand is near the guard's release force: the leader stops well before it would let go
    k = int(np.argmax(state == HOLDING))
    dev = np.linalg.norm(profiles['blocked_hand_forces'][k] - profiles['blocked_rest_forces'], axis=1)
    assert dev.max() < 0.75 * GraspGuardParams().release_force_n
    # it slowed before it stopped: the pace fell through (0, 1) first
    assert ((pace > 0.0) & (pace < 1.0) & (t < held[0])).any()


def test_a_crashed_follower_is_felt_within_0_6_s(profiles):
    """Before it tips over (its grasp guard opened the leader's hands 0.65 s after the crash in that run)."""
    t, pace, state, _ = _replay(profiles, 'crash')
    assert (pace[t < FAULT_T] == 1.0).all()
    held = t[state == HOLDING]
    assert held.size and FAULT_T < held[0] < FAULT_T + 0.6


def test_in_the_paced_run_the_leader_resumes_only_once_the_block_is_over_and_gets_back_to_speed(profiles):
    t, pace, state, _ = _replay(profiles, 'blocked_on')
    holding = state == HOLDING
    first = t[holding][0]
    assert FAULT_T < first < BLOCK_END_T
    after_first_hold = t >= first
    leaves = t[after_first_hold & ~holding]
    assert leaves.size and leaves[0] > BLOCK_END_T          # it never walked on while the follower was blocked
    full = t[(t > BLOCK_END_T) & (state == FOLLOWING)]
    assert full.size and full[-1] - full[0] > 1.0           # and it got back to the task's own pace


def test_disabled_it_feels_the_same_drag_but_keeps_the_pace(profiles):
    off = dataclasses.replace(ON, enabled=False)
    _, pace_off, state_off, drag_off = _replay(profiles, 'blocked', off)
    _, _, _, drag_on = _replay(profiles, 'blocked')
    assert (pace_off == 1.0).all() and (state_off == FOLLOWING).all()
    np.testing.assert_array_equal(drag_off, drag_on)
