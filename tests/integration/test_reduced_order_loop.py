"""Reduced-order closed loop: leader and follower carry a rigid planar object (paper Sect. VII, scenario 1).

Each agent is a kinematic walker: its feet follow its own footstep plan (swing foot interpolated with
``swing_trajectory``), its frame F is the feet midpoint with the support foot's yaw, and its hands run
the admittance of Sect. IV. The object is rigid and massless: its pose is set by the leader's (stiff)
hands; the follower's hands are tied to the object's handles by stiff grasp springs, whose forces drive
the follower's admittance, and the reaction is shared by the leader's hands. The leader plans from the
commanded object velocity (0.05 -> 0.10 -> 0.05 m/s, 10 s each); the follower knows only its hands.
"""

import math

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE, LEADER_ADMITTANCE, HandAdmittance, nominal_vertical_force
from coop_control.follower_planner import FollowerFootstepPlanner, FollowerPlannerParams
from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, gait_phase, initial_plan
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams, rigid_point_velocity
from coop_control.local_frame import LocalFrame, local_frame
from coop_control.rotations import rotation_2d
from coop_control.swing import swing_trajectory

DT = 0.01
GAIT = GaitParams()
R_REF_L = np.array([0.25, 0.2, 0.8])
R_REF_R = np.array([0.25, -0.2, 0.8])
HALF_LENGTH_M = 0.5              # object handles at x = -+0.5 of the object frame
GRASP_STIFFNESS_NPM = 1000.0
PROFILE = [(0.0, 0.05), (10.0, 0.10), (20.0, 0.05)]


class Walker:
    """Feet that land exactly on the plan; the swing foot moves from lift-off to ``steps[1]``."""

    def __init__(self, centre_xy, yaw: float):
        off = rotation_2d(yaw) @ np.array([0.0, 0.5 * GAIT.step_width_m])
        c = np.asarray(centre_xy, dtype=float)
        left = Footstep(*(c + off), yaw, Foot.LEFT, 0.0, GAIT.step_duration_s)
        right = Footstep(*(c - off), yaw, Foot.RIGHT, 0.0, GAIT.step_duration_s)
        self.plan: FootstepPlan = initial_plan(left, right, 0.0, GAIT)
        self.feet = {Foot.LEFT: left.position, Foot.RIGHT: right.position}
        self.lift_off = dict(self.feet)

    def advance(self, t_s: float) -> None:
        phase = gait_phase(self.plan, t_s, GAIT.double_support_s)
        support = self.plan.steps[phase.step_index]
        swing = support.foot.other
        self.feet[support.foot] = support.position
        if phase.double_support:
            self.lift_off[swing] = self.feet[swing]
        elif phase.step_index + 1 < len(self.plan.steps):
            target = self.plan.steps[phase.step_index + 1].position
            pos, _, _ = swing_trajectory(np.r_[self.lift_off[swing], 0.0], np.r_[target, 0.0], phase.phase,
                                         support.duration_s - GAIT.double_support_s, GAIT.swing_height_m)
            self.feet[swing] = pos[:2]

    def frame(self, t_s: float) -> LocalFrame:
        support = self.plan.steps[gait_phase(self.plan, t_s, GAIT.double_support_s).step_index]
        return local_frame(self.feet[Foot.LEFT], self.feet[Foot.RIGHT], support.theta)


def _object_speed(t_s: float) -> float:
    return [v for t0, v in PROFILE if t_s >= t0][-1]


def run(seconds: float = 30.0, twist_of_t=None) -> dict:
    """Simulate; ``twist_of_t(t) -> (vx, vy, yaw_rate)`` object twist (default: the scenario-1 profile)."""
    leader, follower = Walker((1.0 + 2 * 0.25, 0.0), math.pi), Walker((0.0, 0.0), 0.0)
    leader_planner = LeaderFootstepPlanner(LeaderPlannerParams(), GAIT)
    follower_planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    f_bar_z = nominal_vertical_force(10.0)
    hands_l = [HandAdmittance(LEADER_ADMITTANCE, DT, r, f_bar_z) for r in (R_REF_L, R_REF_R)]
    hands_f = [HandAdmittance(FOLLOWER_ADMITTANCE, DT, r, f_bar_z) for r in (R_REF_L, R_REF_R)]
    weight = np.array([0.0, 0.0, 0.5 * f_bar_z])
    log = {'t': [], 'follower_x': [], 'leader_x': [], 'displacement': [], 'clamped': 0, 'object_yaw': [],
           'follower_yaw': []}
    for k in range(int(seconds / DT)):
        t = k * DT
        frame_l, frame_f = leader.frame(t), follower.frame(t)
        # object pose from the leader's hands (its left hand is on the object's -y side)
        hl = [frame_l.to_world(h.r) for h in hands_l]
        seg = hl[0] - hl[1]
        yaw = math.atan2(seg[0], -seg[1])
        centre = 0.5 * (hl[0] + hl[1])[:2] - rotation_2d(yaw) @ np.array([HALF_LENGTH_M, 0.0])
        handles = [np.r_[centre + rotation_2d(yaw) @ np.array([-HALF_LENGTH_M, side]), 0.8] for side in (0.2, -0.2)]
        # grasp springs: force of the object on each follower hand; the reaction is shared by the leader
        forces_f = [GRASP_STIFFNESS_NPM * (hd - frame_f.to_world(h.r)) + weight for hd, h in zip(handles, hands_f,
                                                                                                 strict=True)]
        reaction = -0.5 * sum(f - weight for f in forces_f)
        for h in hands_l:
            h.step(reaction + weight, frame_l)
        for h, f in zip(hands_f, forces_f, strict=True):
            h.step(f, frame_f)
            log['clamped'] += int(np.any(h.clamped))
        # planners
        twist = np.array([_object_speed(t), 0.0, 0.0]) if twist_of_t is None else np.asarray(twist_of_t(t))
        v_leader = rigid_point_velocity(centre, yaw, twist, frame_l.origin_xy)
        leader.plan = leader_planner.plan(t, leader.plan, v_leader)
        follower.plan = follower_planner.update(t, follower.plan, hands_f[0].r, hands_f[1].r, R_REF_L, R_REF_R,
                                                frame_f, DT)
        leader.advance(t + DT)
        follower.advance(t + DT)
        log['t'].append(t + DT)
        log['follower_x'].append(follower.frame(t + DT).origin_xy[0])
        log['leader_x'].append(leader.frame(t + DT).origin_xy[0])
        log['object_yaw'].append(yaw)
        log['follower_yaw'].append(follower.plan.steps[0].theta)
        log['displacement'].append(max(float(np.max(np.abs(h.r - h.r_ref))) for h in hands_f))
    log['failures'] = follower_planner.failures
    return {key: np.asarray(v) if isinstance(v, list) else v for key, v in log.items()}


def _mean_velocity(log: dict, key: str, t0: float, t1: float) -> float:
    i0, i1 = (int(round(t / DT)) - 1 for t in (t0, t1))
    return float((log[key][i1] - log[key][i0]) / (log['t'][i1] - log['t'][i0]))


def test_follower_tracks_the_leader_speed_changes():
    log = run(30.0)
    assert log['failures'] == 0
    for (t0, v), t_end in zip(PROFILE, (10.0, 20.0, 30.0), strict=True):
        v_leader = _mean_velocity(log, 'leader_x', t0 + 5.0, t_end)
        v_follower = _mean_velocity(log, 'follower_x', t0 + 5.0, t_end)
        assert abs(v_leader - v) < 0.01, (t0, v_leader)
        assert abs(v_follower - v) < 0.02, (t0, v_follower)
    # the grasp is kept: hand displacements stay inside the safety bound, the robots neither collide nor part
    assert log['clamped'] == 0
    assert np.max(log['displacement']) < 0.15
    gap = log['leader_x'] - log['follower_x']
    assert np.all(np.abs(gap - 1.5) < 0.15)


def test_follower_turns_with_the_object():
    """A curve (0.08 m/s, 0.06 rad/s after 3 s): the transportation axis makes the follower's feet turn along."""
    log = run(15.0, lambda t: (0.08, 0.0, 0.06 if t > 3.0 else 0.0))
    assert log['failures'] == 0 and log['clamped'] == 0
    assert log['object_yaw'][-1] > 0.6
    lag = log['object_yaw'][-300:] - log['follower_yaw'][-300:]
    assert np.all(np.abs(lag) < 0.1), lag
