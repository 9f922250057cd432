"""Headless walk of one humanoid in MuJoCo under IS-MPC + whole-body QP: metrics and a plot.

Patterns (:data:`PATTERNS`): stand (10 s), forward (1 m at 0.1 m/s), lateral (0.3 m), turn (45 deg),
all (stand 3 s, forward 2 m at 0.1 m/s, lateral 0.5 m, turn 90 deg, stop). :func:`run` walks a pattern,
:func:`plot` draws it, :func:`write_walk` writes ``walk_metrics.json`` and ``walk.png``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import mujoco
import numpy as np

from coop_control.agent import Agent, AgentParams
from coop_control.constants import GRAVITY_MPS2
from coop_control.footstep import GaitParams
from coop_control.ismpc import MpcParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_control.wbc import WbcParams
from coop_sim.metrics import contact_zmp_xy, percentiles_ms, tracking_metrics
from coop_sim.world import RobotPlacement, World

P50_P99 = ('p50', 'p99')

STAND_S = 0.5           # standing before the first step in walking patterns
# (duration s, vx m/s, vy m/s, yaw rate rad/s) segments, world-frame velocities of the stance centre
PATTERNS: dict[str, list[tuple[float, float, float, float]]] = {
    'stand': [(10.0, 0.0, 0.0, 0.0)],
    'forward': [(10.0, 0.1, 0.0, 0.0), (1.5, 0.0, 0.0, 0.0)],
    'lateral': [(6.0, 0.0, 0.05, 0.0), (1.5, 0.0, 0.0, 0.0)],
    'turn': [(6.0, 0.0, 0.0, math.radians(7.5)), (1.5, 0.0, 0.0, 0.0)],
    'all': [(3.0, 0.0, 0.0, 0.0), (20.0, 0.1, 0.0, 0.0), (10.0, 0.0, 0.05, 0.0),
            (12.0, 0.0, 0.0, math.radians(7.5)), (2.0, 0.0, 0.0, 0.0)],
}


@dataclasses.dataclass(frozen=True)
class Push:
    """A constant force on the torso (world frame) from ``t_s`` for ``duration_s``."""

    t_s: float
    duration_s: float
    force_n: tuple[float, float, float]


def run(pattern: str, robot_name: str = 'g1', hand_mass_kg: float = 0.0, duration_scale: float = 1.0,
        progress: bool = True, com_generator: str = 'auto', mpc_state: str | None = None,
        push: Push | None = None, wbc_params: WbcParams | None = None, mpc_params: MpcParams | None = None) -> dict:
    """Run a pattern; returns the metrics dict plus a ``trace`` entry (arrays for plotting). ``hand_mass_kg``: a
    weight hung at each wrist, which the agent is given as its known hand load (as a carrier's wrist sensors give it).

    Whole-body tracking (:func:`coop_sim.metrics.tracking_metrics`): the world's ground-truth CoM against the CoM
    acceleration the agent commanded, and the agent's ZMP reference against the ZMP of the sole contact forces of
    the control period that followed it. ``mpc_state``: :attr:`AgentParams.mpc_state` (None: its default). ``push``: a
torso push during the walk (the run stops early at a fall). ``wbc_params``: the whole-body QP's weights, ``mpc_params``
    the IS-MPC's (None: the defaults)."""
    mpc_state = AgentParams().mpc_state if mpc_state is None else mpc_state
    robot = load_robot(robot_name)
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    hand_force = -GRAVITY_MPS2 * hand_mass_kg
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait),
                  AgentParams(vertical_hand_force_n=2.0 * hand_force, com_generator=com_generator,
                              mpc_state=mpc_state), wbc_params=wbc_params, mpc_params=mpc_params)
    for side in (0, 1):
        world.set_wrist_wrench('r0', side, np.array([0.0, 0.0, hand_force]))
    hand_forces = np.array([[0.0, 0.0, hand_force]] * 2) if hand_mass_kg else None   # known, as a carrier's wrists
    torso = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, f'r0/{robot.torso_frame}')
    segments = [(d * duration_scale, vx, vy, wz) for d, vx, vy, wz in PATTERNS[pattern]]
    walking = pattern != 'stand'
    if walking and pattern != 'all':
        segments = [(STAND_S, 0.0, 0.0, 0.0)] + segments
    t_end = sum(s[0] for s in segments)
    bounds = np.cumsum([s[0] for s in segments])
    n_ticks = int(round(t_end / world.control_period_s))
    z_nominal = float(robot.q_standing[2])
    start_walk_t = segments[0][0] if walking else math.inf
    trace = {k: [] for k in ('t', 'com', 'com_ref', 'zmp_ref', 'base_z', 'com_true', 'com_acc_cmd', 'zmp_contact')}
    mpc_ms, wbc_ms, tick_ms = [], [], []
    fallen, wall0 = False, time.perf_counter()
    min_base_ratio = 1.0
    for k in range(n_ticks):
        s = world.state('r0')
        t = s.t_s
        seg = min(int(np.searchsorted(bounds, t, side='right')), len(segments) - 1)
        _, vx, vy, wz = segments[seg]
        if walking and agent.plan is None and t >= start_walk_t - 1e-9:
            agent.start_walking(t)
        if push is not None:
            on = push.t_s <= t + 1e-9 < push.t_s + push.duration_s
            world.data.xfrc_applied[torso, :3] = push.force_n if on else 0.0
        com_true = world.com_m('r0')
        out = agent.tick(s, planner_args=(np.array([vx, vy, wz]),), hand_forces_world=hand_forces)
        world.apply_command('r0', out.command)
        world.step()
        trace['com_true'].append(com_true)
        trace['com_acc_cmd'].append(out.com_acceleration_ref_mps2[:2])
        trace['zmp_contact'].append(contact_zmp_xy(world.foot_contact_wrenches('r0')))
        if agent.plan is not None:
            mpc_ms.append(out.mpc_ms)
        wbc_ms.append(out.wbc_ms)
        tick_ms.append(out.tick_ms)
        for key, val in (('t', t), ('com', out.com_m), ('com_ref', out.com_ref_m), ('zmp_ref', out.zmp_ref_xy),
                         ('base_z', s.base_position_m[2])):
            trace[key].append(val)
        min_base_ratio = min(min_base_ratio, s.base_position_m[2] / z_nominal)
        if min_base_ratio < 0.7:
            fallen = True
            break
        if progress and k % 100 == 0:
            print(f'[walk {pattern}] t={t:5.1f}/{t_end:.1f} s  com=({out.com_m[0]:+.3f}, {out.com_m[1]:+.3f}) '
                  f'steps={len(agent.landings)}', flush=True)
    wall = time.perf_counter() - wall0
    com, ref = np.array(trace['com']), np.array(trace['com_ref'])
    errs = [float(np.linalg.norm(L.planned.position - L.measured_xy)) for L in agent.landings]
    n = len(trace['t'])
    tracking = tracking_metrics(np.array(trace['t']), np.array(trace['com_true'][:n]),
                                np.array(trace['com_acc_cmd'][:n]), np.array(trace['zmp_ref']),
                                np.array(trace['zmp_contact'][:n]))
    return {
        'pattern': pattern, 'robot': robot_name, 'hand_mass_kg': hand_mass_kg,
        'fallen': fallen, 'sim_time_s': float(len(trace['t']) * world.control_period_s), 'wall_time_s': wall,
        'realtime_factor': float(len(trace['t']) * world.control_period_s / wall),
        'footsteps_landed': len(errs), 'footstep_error_max_m': max(errs) if errs else 0.0,
        'com_tracking_rmse_m': float(np.sqrt(np.mean(np.sum((com - ref)[:, :2] ** 2, axis=1)))),
        'com_drift_max_m': float(np.max(np.linalg.norm((com - com[0])[:, :2], axis=1))),
        'min_base_height_ratio': float(min_base_ratio),
        'wbc_ms': percentiles_ms(wbc_ms, P50_P99), 'mpc_ms': percentiles_ms(mpc_ms, P50_P99),
        'tick_ms': percentiles_ms(tick_ms, P50_P99),
        'wbc_failures': agent.wbc.failures, 'wbc_cold_retries': agent.wbc.retries,
        'com_generator': agent.generator_used or 'stand', 'mpc_state': mpc_state, **tracking,
        'final_base_xy_yaw': [float(com[-1, 0]), float(com[-1, 1]),
                              float(np.mean([L.measured_yaw for L in agent.landings[-2:]])) if errs else 0.0],
        'trace': trace, 'landings': agent.landings,
    }


def plot(result: dict, path: pathlib.Path) -> None:
    """``walk.png``: CoM, IS-MPC reference, ZMP reference and footsteps from above; lateral signals in time."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    tr = result['trace']
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    com, ref, zmp = np.array(tr['com']), np.array(tr['com_ref']), np.array(tr['zmp_ref'])
    ax1.plot(com[:, 0], com[:, 1], label='CoM')
    ax1.plot(ref[:, 0], ref[:, 1], '--', label='CoM ref (IS-MPC)')
    ax1.plot(zmp[:, 0], zmp[:, 1], ':', label='ZMP ref')
    for i, L in enumerate(result['landings']):
        ax1.plot(L.planned.x, L.planned.y, 'ks', mfc='none', label='planned' if i == 0 else None)
        ax1.plot(L.measured_xy[0], L.measured_xy[1], 'r+', label='landed' if i == 0 else None)
    ax1.set_aspect('equal')
    ax1.set_xlabel('x [m]')
    ax1.set_ylabel('y [m]')
    ax1.legend(fontsize=8)
    t = np.array(tr['t'])
    ax2.plot(t, com[:, 1], label='CoM y')
    ax2.plot(t, ref[:, 1], '--', label='CoM ref y')
    ax2.plot(t, zmp[:, 1], ':', label='ZMP ref y')
    ax2.plot(t, com[:, 0] - ref[:, 0], label='CoM x error')
    ax2.set_xlabel('t [s]')
    ax2.legend(fontsize=8)
    err_cm, rmse_cm = result['footstep_error_max_m'] * 100, result['com_tracking_rmse_m'] * 100
    fig.suptitle(f"{result['pattern']}: fallen={result['fallen']}  footstep err max {err_cm:.1f} cm  "
                 f"CoM RMSE {rmse_cm:.1f} cm")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def metrics_of(result: dict) -> dict:
    """The JSON-ready metrics of a :func:`run` result (without its trace and landings)."""
    return {k: v for k, v in result.items() if k not in ('trace', 'landings')}


def write_walk(out: pathlib.Path, pattern: str, robot_name: str = 'g1', hand_mass_kg: float = 0.0,
               duration_scale: float = 1.0, com_generator: str = 'auto', mpc_state: str | None = None,
               wbc_params: WbcParams | None = None) -> dict:
    """Run a pattern and write ``out/walk.png`` and ``out/walk_metrics.json``; returns the metrics."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = run(pattern, robot_name, hand_mass_kg, duration_scale, com_generator=com_generator, mpc_state=mpc_state,
                 wbc_params=wbc_params)
    plot(result, out / 'walk.png')
    metrics = metrics_of(result)
    (out / 'walk_metrics.json').write_text(json.dumps(metrics, indent=2))
    return metrics
