"""Bookkeeping of one scenario run, without ROS: ground truth per tick, end conditions, metrics.

It observes the world and never changes it. Driven by :mod:`coop_sim.episode_loop` over either
transport (ROS 2 or in process), so both report the same ``metrics.json`` keys (ARCHITECTURE.md) and
``timeseries.npz`` arrays.
"""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Callable, Collection, Sequence

import mujoco
import numpy as np

from coop_control.constants import GRAVITY_MPS2
from coop_control.footstep import GaitParams
from coop_control.lip import pendulum_frequency
from coop_control.rotations import yaw_of_matrix
from coop_control.task import Task
from coop_sim.coop_world import CoopWorld, GraspStatus
from coop_sim.metrics import (
    Reference,
    com_acceleration_fit,
    contact_zmp_xy,
    follower_velocity_rmse_mps,
    lip_disturbance_xy,
    min_obstacle_clearance_m,
    object_path_rmse_m,
    observer_w_rmse_ratio,
    percentiles_ms,
    zmp_tracking_rmse_m,
)
from coop_sim.video import VIDEO_FRAME_RATE_HZ

SCENARIO_REFERENCE = 'scenario'     # metrics.json reference_source of a run that follows its scenario's profile

TIMING_NAMES = ('mpc', 'footsteps', 'wbc', 'tick')
HAND_FORCE_FROM_S = 0.2     # max_follower_hand_force_n ignores the grasp's settling transient (about 700 N at t = 0)


def fallen(world: CoopWorld, agent: str, nominal_base_height_m: float) -> bool:
    """Base below 70 % of its nominal height, or tilted by more than 45 degrees."""
    st = world.state(agent)
    x, y, _, _ = st.base_quat_xyzw
    up_z = 1 - 2 * (x * x + y * y)     # z component of the base z axis
    return bool(st.base_position_m[2] < 0.7 * nominal_base_height_m or up_z < math.cos(math.radians(45)))


def json_safe(value):
    """NaN and infinities become null (strict JSON readers reject them)."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Episode:
    """Record the world each control period, detect the end of the run, and write its metrics."""

    def __init__(self, world: CoopWorld, snapshot_period_s: float = 0.5, frame_rate_hz: float = VIDEO_FRAME_RATE_HZ):
        self.world = world
        self.scenario = world.scenario
        self.t: list[float] = []
        self.object: list[np.ndarray] = []
        self.com: dict[str, list[np.ndarray]] = {a: [] for a in world.agents}
        self.base: dict[str, list[np.ndarray]] = {a: [] for a in world.agents}
        self.hand_force: dict[str, float] = dict.fromkeys(world.agents, 0.0)
        self.landed: dict[str, list[tuple[float, float, float, int, float]]] = {a: [] for a in world.agents}
        # what each agent reports about itself: (mpc, footsteps, wbc, tick) ms, and (t, delta_p x, y)
        self.timing: dict[str, list[tuple[float, float, float, float]]] = {a: [] for a in world.agents}
        self.delta_p: dict[str, list[tuple[float, float, float]]] = {a: [] for a in world.agents}
        self.status: dict[str, list[tuple[float, int, int, int]]] = {a: [] for a in world.agents}
        # what each agent commanded: (t, CoM acceleration x, y to its WBC, planned ZMP x, y, w_hat x, y), its mpc_state
        self.commanded: dict[str, list[tuple[float, ...]]] = {a: [] for a in world.agents}
        self.mpc_state: dict[str, str] = {}
        # ground truth of whole-body tracking per record: the sole contact ZMP and the true w of eq. (1)
        self.zmp_contact: dict[str, list[np.ndarray]] = {a: [] for a in world.agents}
        # what eq. (1) needs of each record beyond the CoM and the ZMP: (t, CoM z velocity, L (3), the hands' total
        # wrench (6)); the true w (:attr:`true_w`) is computed from them when asked, over all records at once
        self._dynamics: dict[str, list[tuple[float, float, np.ndarray, np.ndarray]]] = {a: [] for a in world.agents}
        robot = world.robot_model
        # the nominal pendulum of eq. (2): one carrier's share of the object's weight on each robot's hands
        share_kg = world.scenario.object.mass_kg / len(world.scenario.carrier_names)
        self.eta_nominal = pendulum_frequency(robot.mass_kg, robot.com_height_m, -GRAVITY_MPS2 * share_kg)
        self.fallen: dict[str, bool] = dict.fromkeys(world.agents, False)
        self.max_grasp_error_m: dict[str, float] = dict.fromkeys(world.agents, 0.0)   # hand to its grasp point
        self.end_reason = 'completed'
        self._contact = {a: np.ones(2, dtype=bool) for a in world.agents}
        self._root_body = {a: mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, f'{a}/pelvis')
                           for a in world.agents}
        self._nominal_base_z = float(world.robot_model.q_standing[2])
        # object-obstacle distance (MuJoCo collision geometry), every tick: the bar must clear the obstacles
        m = world.model
        self._object_geoms = [g for g in range(m.ngeom)
                              if m.geom_bodyid[g] == world.object_body and (m.geom_contype[g] or m.geom_conaffinity[g])]
        self._obstacle_geoms = [g for g in range(m.ngeom)
                                if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or '').startswith('obstacle')]
        self.object_obstacle_distance: list[float] = []
        # the whole state every snapshot_period_s (stroboscopic renders of the run, coop_sim.plots)
        self.snapshot_period_s = snapshot_period_s
        self.snapshot_t: list[float] = []
        self.snapshot_qpos: list[np.ndarray] = []
        # and at the video's frame rate (coop_sim.video renders the run after it, from these)
        self.frame_rate_hz = frame_rate_hz
        self.frame_t: list[float] = []
        self.frame_qpos: list[np.ndarray] = []
        # the object twist commanded for each tick's step (object frame: vx, vy, yaw rate), what the run is judged by
        self.commanded_twist: list[tuple[float, float, float]] = []
        self.reference_source = SCENARIO_REFERENCE
        self._command_topic = ''
        self._twist_now: Callable[[], tuple[float, float, float] | None] | None = None

    def follow_commands(self, topic: str, twist_now: Callable[[], tuple[float, float, float] | None]) -> None:
        """Judge the run by the twists commanded on ``topic`` (a teleoperated run), not by the scenario's profile
        the leader never saw: ``twist_now()`` is the twist in force, read every tick (None: none has arrived and
        the leader side still follows the scenario's profile)."""
        self._command_topic, self._twist_now = topic, twist_now

    def record_command(self) -> None:
        """The object twist in force for the physics step about to run (after this tick's commands and inputs)."""
        twist = self._twist_now() if self._twist_now is not None else None
        if twist is None:
            twist = self.scenario.velocity_at(self.world.time_s)
        else:
            self.reference_source = self._command_topic
        self.commanded_twist.append(tuple(float(v) for v in twist))

    def commanded_per_sample(self) -> np.ndarray:
        """(len(t), 3) the twist commanded from each recorded instant on (the last one held to the end)."""
        rows = list(self.commanded_twist[:len(self.t)])
        if not rows:
            return np.array([self.scenario.velocity_at(ti) for ti in self.t]).reshape(-1, 3)
        return np.array(rows + [rows[-1]] * (len(self.t) - len(rows))).reshape(-1, 3)

    def reference_task(self) -> Reference:
        """What the object was asked to follow: the scenario, or (a teleoperated run) the recorded commanded twists
        as a :class:`coop_control.task.Task` whose reference path is their integral."""
        if self.reference_source == SCENARIO_REFERENCE or not self.commanded_twist:
            return self.scenario
        rows = []
        for t, twist in zip(self.t, self.commanded_per_sample().tolist(), strict=True):
            if not rows or (t > rows[-1][0] and list(rows[-1][1:]) != twist):
                rows.append((float(t), *twist))
        return Task(velocity_profile=tuple(rows))

    def record(self) -> None:
        w, d = self.world, self.world.data
        self.t.append(w.time_s)
        pos, _ = w.object_pose()
        self.object.append(np.array([pos[0], pos[1], pos[2], w.object_yaw()]))
        for a in w.agents:
            st = w.state(a)
            body = self._root_body[a]
            self.com[a].append(d.subtree_com[body].copy() if body >= 0 else st.base_position_m)
            self.base[a].append(st.base_position_m.copy())
            self._record_dynamics(a)
            if w.time_s >= HAND_FORCE_FROM_S:      # the welds' first ticks (grasp set at reset) are not the carry
                self.hand_force[a] = max(self.hand_force[a],
                                         float(np.max(np.linalg.norm(st.wrist_force_n, axis=1))))
            for k in range(2):
                if st.foot_contact[k] and not self._contact[a][k]:
                    g = w.robots[a].foot_geoms[k]
                    xmat = d.geom_xmat[g].reshape(3, 3)
                    self.landed[a].append((float(d.geom_xpos[g][0]), float(d.geom_xpos[g][1]),
                                           yaw_of_matrix(xmat), k, w.time_s))
            self._contact[a] = st.foot_contact.copy()
        if self._obstacle_geoms:
            self.object_obstacle_distance.append(self.object_obstacle_clearance_now())
        if not self.snapshot_t or w.time_s >= self.snapshot_t[-1] + self.snapshot_period_s - 1e-9:
            self.snapshot_t.append(w.time_s)
            self.snapshot_qpos.append(d.qpos.copy())
        if w.time_s >= len(self.frame_t) / self.frame_rate_hz - 1e-6:
            self.frame_t.append(w.time_s)
            self.frame_qpos.append(d.qpos.copy())

    def _record_dynamics(self, agent: str) -> None:
        """The contact ZMP, and what the true w of eq. (1) needs of this record (:meth:`true_w_rows`)."""
        w = self.world
        zmp = contact_zmp_xy(w.foot_contact_wrenches(agent))
        velocity, momentum = w.com_velocity_mps(agent), w.angular_momentum(agent)
        self._dynamics[agent].append((w.time_s, float(velocity[2]), momentum, w.hand_wrenches(agent).sum(axis=0)))
        self.zmp_contact[agent].append(zmp)

    def true_w_rows(self, agent: str, first: int = 0) -> np.ndarray:
        """(n, 2) the true w (eq. 1) of ``agent`` at its records ``first`` on: z_c'' and L_dot by a difference over
        the control period before each record (NaN at the first record, and where the time did not advance)."""
        rows = self._dynamics[agent][max(first - 1, 0):]
        out = np.full((len(self._dynamics[agent]) - first, 2), np.nan)
        if len(rows) < 2:
            return out
        t = np.array([r[0] for r in rows])
        velocity_z = np.array([r[1] for r in rows])
        momentum = np.array([r[2] for r in rows])
        hands = np.array([r[3] for r in rows])
        com = np.array(self.com[agent][max(first - 1, 0):len(self._dynamics[agent])])
        zmp = np.array(self.zmp_contact[agent][max(first - 1, 0):len(self._dynamics[agent])])
        advanced = t[1:] > t[:-1]
        dt = np.where(advanced, t[1:] - t[:-1], 1.0)
        acc_z = (velocity_z[1:] - velocity_z[:-1]) / dt
        momentum_rate = (momentum[1:] - momentum[:-1]) / dt[:, None]
        true_w = lip_disturbance_xy(self.world.robot_model.mass_kg, self.eta_nominal, com[1:], acc_z, momentum_rate,
                                    hands[1:, :3], hands[1:, 3:], zmp[1:])
        true_w[~advanced] = np.nan
        out[len(out) - len(true_w):] = true_w
        return out

    @property
    def true_w(self) -> dict[str, np.ndarray]:
        """Every agent's true w (eq. 1) at every record, (n, 2) (:meth:`true_w_rows`)."""
        return {a: self.true_w_rows(a) for a in self.world.agents}

    def object_obstacle_clearance_now(self, distmax_m: float = 1.0) -> float:
        """Smallest distance (m) between the object's collision geoms and the obstacles' (negative: penetration),
        capped at ``distmax_m``; ``mujoco.mj_geomDistance`` on the current state."""
        m, d = self.world.model, self.world.data
        best = distmax_m
        for a in self._object_geoms:
            for b in self._obstacle_geoms:
                best = min(best, float(mujoco.mj_geomDistance(m, d, a, b, distmax_m, None)))
        return best

    def report(self, agent: str, t_s: float, timings_ms: tuple[float, float, float, float],
               delta_p_xy: tuple[float, float], status: int = 0, rejected_inputs: int = 0,
               solver_failures: int = 0, com_acceleration_xy: Sequence[float] = (math.nan, math.nan),
               zmp_ref_xy: Sequence[float] = (math.nan, math.nan), w_hat_xy: Sequence[float] = (math.nan, math.nan),
               mpc_state: str = '') -> None:
        """What an agent says about its own tick (from its gait state; ``status`` is a GaitState STATUS_*), and what it
        commanded: the CoM acceleration to its whole-body QP, the planned ZMP, the w_hat it planned against."""
        self.timing[agent].append(tuple(float(v) for v in timings_ms))
        self.delta_p[agent].append((float(t_s), float(delta_p_xy[0]), float(delta_p_xy[1])))
        self.status[agent].append((float(t_s), int(status), int(rejected_inputs), int(solver_failures)))
        self.commanded[agent].append((float(t_s), *(float(v) for v in (*com_acceleration_xy[:2], *zmp_ref_xy[:2],
                                                                      *w_hat_xy[:2]))))
        if mpc_state:
            self.mpc_state[agent] = mpc_state

    def agent_tracking(self, agent: str) -> dict:
        """One agent's ``metrics.json`` entry of whole-body tracking: ``com_acc_slope`` and ``com_acc_r2`` ({x, y}: the
        ground-truth CoM's acceleration vs the commanded one), ``zmp_tracking_rmse_m`` (planned ZMP vs the contact ZMP
        of the control period that followed), ``observer_w_rmse_ratio`` ({x, y}: w_hat vs the true w of eq. 1) and
        ``mpc_state``."""
        nan_xy = {'x': math.nan, 'y': math.nan}
        out = {'mpc_state': self.mpc_state.get(agent, ''), 'com_acc_slope': dict(nan_xy), 'com_acc_r2': dict(nan_xy),
               'zmp_tracking_rmse_m': math.nan, 'observer_w_rmse_ratio': dict(nan_xy)}
        rows = np.array(self.commanded[agent]).reshape(-1, 7)
        t = np.array(self.t)
        idx = np.searchsorted(t, rows[:, 0] - 1e-6)        # the record of each commanded tick's instant
        rows, idx = rows[idx + 1 < len(t)], idx[idx + 1 < len(t)]
        if len(rows) < 2:
            return out
        try:
            out.update(com_acceleration_fit(rows[:, 0], np.array(self.com[agent])[idx], rows[:, 1:3]))
        except ValueError:                                 # a run shorter than the derivative's window
            pass
        out['zmp_tracking_rmse_m'] = zmp_tracking_rmse_m(rows[:, 0], rows[:, 3:5],
                                                         np.array(self.zmp_contact[agent])[idx + 1])
        out['observer_w_rmse_ratio'] = observer_w_rmse_ratio(rows[:, 0], rows[:, 5:7],
                                                             np.array(self.true_w[agent])[idx])
        return out

    def update_falls(self) -> dict[str, bool]:
        """After a physics step: which agents have fallen so far (a fall is never undone)."""
        for a in self.world.agents:
            self.fallen[a] = self.fallen[a] or fallen(self.world, a, self._nominal_base_z)
        return dict(self.fallen)

    def fall_ended(self, crashed: Collection[str] = ()) -> str | None:
        """After :meth:`update_falls`: a fall that ends the run now (a ``crashed`` agent's does not: what counts
        is that the others stay up), else None."""
        if any(f for a, f in self.fallen.items() if a not in crashed):
            self.end_reason = 'fall: ' + ', '.join(a for a, f in self.fallen.items() if f)
            return self.end_reason
        return None

    def grasp_ended(self, grasp: GraspStatus) -> str | None:
        """A lost grasp that ends the run now (the reason names the robot whose hand strayed furthest), else None."""
        for a, e in grasp.error_by_agent_m.items():
            self.max_grasp_error_m[a] = max(self.max_grasp_error_m.get(a, 0.0), e)
        if not grasp.kept:
            who = f'{grasp.worst_agent} ' if grasp.worst_agent else ''
            self.end_reason = f'grasp lost ({who}hand error {grasp.max_error_m:.3f} m)'
            return self.end_reason
        return None

    def metrics(self, wall_time_s: float, **extra) -> dict:
        """The ``metrics.json`` content (keys in ARCHITECTURE.md)."""
        world, scenario = self.world, self.scenario
        t = np.array(self.t)
        obj = np.array(self.object)
        reference = self.reference_task()
        m = {
            'scenario': scenario.name,
            'completed': self.end_reason == 'completed',
            'end_reason': self.end_reason,
            'fallen': dict(self.fallen),
            'grasp_kept': not world.grasp_lost and not world.hands_opened_s,   # a robot that let go did not keep it
            'sim_time_s': float(world.time_s),
            'wall_time_s': float(wall_time_s),
            'realtime_factor': float(world.time_s / max(wall_time_s, 1e-9)),
            'object_path_rmse_m': object_path_rmse_m(t, obj[:, :2], reference) if len(t) else None,
            'reference_source': self.reference_source,
        }
        m.update(extra)
        followers = [a for a in world.followers if len(self.base[a]) > 1]
        clearances = {}
        if scenario.obstacles:
            foot = world.robot_model.foot_box_size_m
            clearances = {a: min_obstacle_clearance_m([p[:3] for p in self.landed[a]], scenario.obstacles_for(a)
                                                     or scenario.obstacles, foot[0], foot[1])
                          for a in world.agents}
            values = [v for v in clearances.values() if v is not None]
            m['min_obstacle_clearance_m'] = min(values) if values else None
            m['obstacle_clearance_by_agent_m'] = clearances
        if followers and len(t) > 1:
            # averaged over whole gait cycles (two steps), so the lateral sway of walking cancels out; the
            # ARCHITECTURE's 1 s windows cut the 1.2 s sway cycle and measure the sway as much as the tracking
            cycle_s = 2.0 * GaitParams().step_duration_s
            per = {}
            for a in followers:
                base = np.array(self.base[a])
                per[a] = {
                    'velocity_rmse_mps': follower_velocity_rmse_mps(t, base[:, :2], reference, base[0, :2],
                                                                    window_s=cycle_s),
                    'velocity_rmse_1s_window_mps': follower_velocity_rmse_mps(t, base[:, :2], reference, base[0, :2],
                                                                              window_s=1.0),
                    'max_hand_force_n': self.hand_force[a],
                    'min_obstacle_clearance_m': clearances.get(a),
                    'max_grasp_error_m': self.max_grasp_error_m.get(a, 0.0),
                    'base_displacement_m': (base[-1, :2] - base[0, :2]).tolist(),
                }
            m['followers'] = per

            def worst(key: str) -> float:
                values = [v[key] for v in per.values()]
                return max(values, key=lambda v: -math.inf if not math.isfinite(v) else v)

            m['follower_velocity_rmse_mps'] = worst('velocity_rmse_mps')        # the worst follower's
            m['follower_velocity_rmse_1s_window_mps'] = worst('velocity_rmse_1s_window_mps')
            m['follower_velocity_window_s'] = cycle_s
            m['follower_base_displacement_m'] = per[followers[0]]['base_displacement_m']
            m['max_follower_hand_force_n'] = worst('max_hand_force_n')
        if self.object_obstacle_distance:
            dist = np.array(self.object_obstacle_distance)
            k = int(np.argmin(dist))
            m['object_obstacle_clearance_m'] = float(dist[k])
            m['object_obstacle_clearance_t_s'] = float(t[k]) if k < len(t) else None
        timing = {}
        for a, rows in self.timing.items():
            if rows:
                arr = np.array(rows)
                timing[a] = {name: percentiles_ms(arr[:, i], ('p50', 'p99'))
                             for i, name in enumerate(TIMING_NAMES)}
        m['timing_ms'] = timing
        # what the agents reported of themselves: time spent holding (GaitState.STATUS_HOLD = 2, or standing after
        # letting go, STATUS_LET_GO = 3), bad inputs, solver failures; and when a robot's hands let go
        m['hold_s'] = {a: float(sum(1 for r in rows if r[1] in (2, 3)) * world.control_period_s)
                       for a, rows in self.status.items() if rows}
        m['hands_opened_s'] = dict(world.hands_opened_s)
        m['rejected_inputs'] = {a: rows[-1][2] for a, rows in self.status.items() if rows}
        m['solver_failures'] = {a: rows[-1][3] for a, rows in self.status.items() if rows}
        m['landed_footsteps'] = {a: len(v) for a, v in self.landed.items()}
        m['agents'] = {a: self.agent_tracking(a) for a in world.agents}
        return m

    def save(self, out: pathlib.Path, metrics: dict) -> None:
        """``metrics.json`` and ``timeseries.npz`` (what :mod:`coop_sim.plots` draws)."""
        reference = self.reference_task()
        out.mkdir(parents=True, exist_ok=True)
        (out / 'metrics.json').write_text(json.dumps(json_safe(metrics), indent=2))
        t = np.array(self.t)
        np.savez_compressed(
            out / 'timeseries.npz', t=t, object=np.array(self.object),
            **{f'com_{a}': np.array(v) for a, v in self.com.items()},
            **{f'base_{a}': np.array(v) for a, v in self.base.items()},
            **{f'landed_{a}': np.array(v).reshape(-1, 5) for a, v in self.landed.items()},
            **{f'delta_p_{a}': np.array(v).reshape(-1, 3) for a, v in self.delta_p.items()},
            **{f'status_{a}': np.array(v).reshape(-1, 4) for a, v in self.status.items()},
            **{f'commanded_{a}': np.array(v).reshape(-1, 7) for a, v in self.commanded.items()},
            **{f'zmp_contact_{a}': np.array(v).reshape(-1, 2) for a, v in self.zmp_contact.items()},
            **{f'true_w_{a}': np.array(v).reshape(-1, 2) for a, v in self.true_w.items()},
            reference=reference.reference_path(t).reshape(-1, 3),
            commanded_velocity=self.commanded_per_sample(),
            reference_source=np.array(self.reference_source),
            object_obstacle_distance=np.array(self.object_obstacle_distance),
            snapshot_t=np.array(self.snapshot_t),
            snapshot_qpos=np.array(self.snapshot_qpos).reshape(len(self.snapshot_t), -1),
            frame_t=np.array(self.frame_t), frame_qpos=np.array(self.frame_qpos).reshape(len(self.frame_t), -1),
        )
