"""Timing bench of the whole stack: IS-MPC vs a dense baseline, footsteps, WBC, messages, physics, and s1's RTF.

The IS-MPC runs in closed loop on the exact LIP (a walking plan at 0.1 m/s, a constant disturbance estimated by
the observer). On the same recorded inputs (a second pass, so that the two share no caches) the baseline solves
the same QP in its textbook form: the ZMP velocities as variables (2C = 332), x and y coupled, 4C one-sided box
rows, 2 stability equalities, built from scratch and handed to a new dense ProxSuite solver each tick,
warm-started with the shifted previous solution. A shorter turning walk times the coupled (varying box yaw)
IS-MPC path, and the follower footstep planner is timed without and with three obstacles on its way.

Stack (``--stack-ticks``): scenario s1 in one process (the episode loop, in process), timing each control
period's physics (MuJoCo, 5 steps), each agent's MPC, footsteps, WBC and whole role tick, and the
message path a tick costs over ROS (sim side: state to JointState, Odometry, 2 WrenchStamped, serialized;
agent side: deserialized and converted back; the JointCommand both ways). ``--s1``: s1 in full with
three processes (coop_sim.launcher, lockstep, no recording), its real-time factor and node timings; ``--ros``:
the same with each process's tick parts (publish, latency, conversion, control, idle).
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np
import proxsuite

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, scripted_walk
from coop_control.ismpc import IsMpc, MpcParams, MpcState, moving_box
from coop_control.lip import ExtendedLip, pendulum_frequency
from coop_control.observer import DisturbanceObserver, ObserverParams
from coop_sim.episode import TIMING_NAMES
from coop_sim.metrics import percentiles_ms


def progress(label: str, k: int, total: int) -> None:
    if total >= 10 and k % max(1, total // 10) == 0:
        print(f'  {label}: {k}/{total}', file=sys.stderr, flush=True)


class PlanWindow:
    """The F-step plan seen at t (footstep.py timeline convention), a new object only when the support changes."""

    def __init__(self, steps: list[Footstep], gait: GaitParams):
        self.steps, self.gait = steps, gait
        self.previous0 = Footstep(0.0, 0.0, 0.0, Foot.LEFT, -gait.step_duration_s, gait.step_duration_s)
        self._j = -1
        self.plan: FootstepPlan | None = None

    def at(self, t_s: float) -> FootstepPlan:
        j = 0
        while j + 1 < len(self.steps) and t_s >= self.steps[j + 1].t_start_s:
            j += 1
        if j != self._j:
            self._j = j
            prev = self.previous0 if j == 0 else self.steps[j - 1]
            self.plan = FootstepPlan(tuple(self.steps[j:j + self.gait.planned_steps + 1]), prev)
        return self.plan


class DenseBaseline:
    """Textbook IS-MPC QP in the ZMP velocities, rebuilt each tick, dense ProxSuite, one-sided box rows."""

    def __init__(self, params: MpcParams, gait: GaitParams, eta: float):
        self.params, self.gait, self.eta = params, gait, eta
        self.n = params.horizon_samples
        delta = CONTROL_PERIOD_S
        self.tail_n = max(1, math.ceil(params.tail_time_constants / (eta * delta)))
        # the same exact stability integral (piecewise-linear ZMP) and anticipative tail as IsMpc
        e = math.exp(-eta * delta)
        a0 = (1.0 - e) / eta
        a1 = (1.0 - e * (1.0 + eta * delta)) / (eta**2 * delta)

        def weights(samples: int) -> np.ndarray:
            decay = eta * e ** np.arange(samples)
            q = np.zeros(samples + 1)
            q[:-1] += decay * (a0 - a1)
            q[1:] += decay * a1
            return q

        self.q = weights(self.n)
        tail = weights(self.n + self.tail_n)[self.n:]
        tail[0] -= self.q[-1]
        tail[-1] += math.exp(-eta * delta * (self.n + self.tail_n))
        self.tail_w = tail
        self.prev_u: np.ndarray | None = None

    def solve(self, t_s: float, state: MpcState, plan: FootstepPlan, w_hat: np.ndarray):
        """Returns (first planned ZMP (2,), build_ms, solve_ms, status)."""
        t0 = time.perf_counter()
        n, eta, delta, prm = self.n, self.eta, CONTROL_PERIOD_S, self.params
        centres, yaws = moving_box(plan, t_s, n + self.tail_n + 1, delta, self.gait.double_support_s)
        mb, yaw = centres[1:n + 1], yaws[1:n + 1]
        tail_c = self.tail_w @ centres[n:]
        low = np.tril(np.ones((n, n))) * delta                         # z_{1..C} = z0 + low @ u
        hess_axis = 2.0 * (np.eye(n) + prm.zmp_centre_weight * low.T @ low)
        hess = np.zeros((2 * n, 2 * n))
        hess[:n, :n] = hess_axis
        hess[n:, n:] = hess_axis
        z0 = np.asarray(state.zmp_xy, dtype=float)
        grad = np.concatenate([2.0 * prm.zmp_centre_weight * low.T @ (z0[a] - mb[:, a]) for a in range(2)])
        row = np.cumsum(self.q[1:][::-1])[::-1] * delta                # d(sum q_i z_i)/du_j
        a_eq = np.zeros((2, 2 * n))
        a_eq[0, :n] = row
        a_eq[1, n:] = row
        b_eq = (np.asarray(state.com_xy) + np.asarray(state.com_velocity_xy) / eta - tail_c + w_hat / eta**2
                - self.q.sum() * z0)
        cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        rot_x = np.hstack([cos * low, sin * low])                      # box-frame x of z - z0
        rot_y = np.hstack([-sin * low, cos * low])
        off_x = cos[:, 0] * (mb[:, 0] - z0[0]) + sin[:, 0] * (mb[:, 1] - z0[1])
        off_y = -sin[:, 0] * (mb[:, 0] - z0[0]) + cos[:, 0] * (mb[:, 1] - z0[1])
        half_x, half_y = prm.zmp_box_x_m / 2, prm.zmp_box_y_m / 2
        c_in = np.vstack([rot_x, -rot_x, rot_y, -rot_y])
        u_in = np.concatenate([off_x + half_x, half_x - off_x, off_y + half_y, half_y - off_y])
        l_in = np.full(4 * n, -1e20)
        qp = proxsuite.proxqp.dense.QP(2 * n, 2, 4 * n)
        qp.settings.eps_abs = prm.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = prm.max_iter
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START
        qp.init(hess, grad, a_eq, b_eq, c_in, l_in, u_in)
        warm = None
        if self.prev_u is not None:
            ux, uy = self.prev_u[:n], self.prev_u[n:]
            warm = np.concatenate([ux[1:], ux[-1:] * 0, uy[1:], uy[-1:] * 0])
        build_ms = (time.perf_counter() - t0) * 1e3
        t1 = time.perf_counter()
        qp.solve(warm, None, None)
        solve_ms = (time.perf_counter() - t1) * 1e3
        status = qp.results.info.status
        self.prev_u = qp.results.x.copy()
        first = z0 + delta * np.array([self.prev_u[0], self.prev_u[n]])
        return first, build_ms, solve_ms, status.name


def bench_mpc(ticks: int, with_baseline: bool, yaw_rate_radps: float, label: str) -> dict:
    gait, params = GaitParams(), MpcParams()
    delta = CONTROL_PERIOD_S
    eta = pendulum_frequency(38.0, 0.75, -49.05)
    window = PlanWindow(scripted_walk(gait, ticks * delta + 1.0, yaw_rate_radps=yaw_rate_radps), gait)
    mpc = IsMpc(params, gait, eta)
    observer = DisturbanceObserver(ObserverParams(), eta, delta)
    baseline = DenseBaseline(params, gait, eta) if with_baseline else None
    plant = ExtendedLip(eta, delta)
    w_true = np.array([0.3, -0.2])
    s = np.zeros((3, 2))
    out: dict[str, list] = {'tick': [], 'solve': [], 'base_solve': [], 'base_tick': [], 'diff': []}
    counts = {'fallback': 0, 'coupled': 0, 'baseline_not_solved': 0}
    replay = []
    for k in range(ticks):      # pass 1: the IS-MPC in closed loop, timed
        progress(label, k, ticks)
        t = k * delta
        plan = window.at(t)
        w_hat = observer.update(s[0], s[1], s[2])
        state = MpcState(s[0].copy(), s[1].copy(), s[2].copy())
        t0 = time.perf_counter()
        res = mpc.step(t, state, plan, w_hat)
        out['tick'].append((time.perf_counter() - t0) * 1e3)
        out['solve'].append(res.solve_ms)
        counts['fallback'] += res.fallback
        counts['coupled'] += res.coupled
        replay.append((t, state, plan, w_hat, res.zmp))
        s = plant.step(s, res.zmp_velocity, w_true)
    if baseline is not None:    # pass 2: the baseline on the very same inputs (separately: no cache interference)
        for k, (t, state, plan, w_hat, zmp) in enumerate(replay):
            progress(label + ' baseline', k, ticks)
            first, b_build, b_solve, status = baseline.solve(t, state, plan, w_hat)
            out['base_solve'].append(b_solve)
            out['base_tick'].append(b_build + b_solve)
            if status == 'PROXQP_SOLVED':
                out['diff'].append(float(np.abs(first - zmp).max()))
            else:
                counts['baseline_not_solved'] += 1
    result = {'mpc_tick_ms': percentiles_ms(out['tick'][1:]), 'mpc_solve_ms': percentiles_ms(out['solve'][1:]),
              'counts': counts}
    if baseline is not None:
        result['baseline_mpc_solve_ms'] = percentiles_ms(out['base_solve'][1:])
        result['baseline_mpc_tick_ms'] = percentiles_ms(out['base_tick'][1:])
        result['baseline_max_first_zmp_difference_m'] = max(out['diff']) if out['diff'] else float('nan')
    return result


def bench_footsteps(ticks: int, obstacles: bool, label: str) -> dict[str, float]:
    from coop_control.follower_planner import FollowerFootstepPlanner, FollowerPlannerParams
    from coop_control.local_frame import LocalFrame
    from coop_control.obstacles import Obstacle

    gait = GaitParams()
    delta = CONTROL_PERIOD_S
    obs = [Obstacle(0.45, 0.05, 0.08), Obstacle(0.9, -0.15, 0.08), Obstacle(1.4, 0.12, 0.1)] if obstacles else []
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), gait, obs)
    window = PlanWindow(scripted_walk(gait, ticks * delta + 1.0), gait)
    plan = window.at(0.0)
    ref_l, ref_r = np.array([0.3, 0.15, 0.0]), np.array([0.3, -0.15, 0.0])
    times = []
    for k in range(ticks):
        progress(label, k, ticks)
        t = k * delta
        support = plan.steps[0]
        frame = LocalFrame(np.array([support.x, support.y]), support.theta)
        pull = np.array([0.05, 0.01 * math.sin(0.5 * t), 0.0])        # the leader pulls forward
        t0 = time.perf_counter()
        plan = planner.update(t, plan, ref_l + pull, ref_r + pull, ref_l, ref_r, frame, delta)
        times.append((time.perf_counter() - t0) * 1e3)
    return percentiles_ms(times[1:])


def bench_stack(ticks: int) -> dict:
    """Per-component timings of s1 in one process (the episode loop over the in-process transport), plus the
    ROS message conversions of each agent's tick."""
    from rclpy.serialization import deserialize_message, serialize_message

    from coop_msgs.msg import JointCommand as JointCommandMsg
    from coop_msgs.msg import SensorBundle
    from coop_ros import conversions as cv
    from coop_sim.inprocess import inprocess_loop
    from coop_sim.scenario import load_scenario

    loop = inprocess_loop(load_scenario('s1'), duration_s=ticks * CONTROL_PERIOD_S)
    world, transport = loop.world, loop.transport
    names = world.robot_model.joint_names
    order = cv.JointOrder(names)
    messages: list[float] = []
    done = [0]
    bundle = SensorBundle()

    def messages_of_tick() -> None:
        """The tick's messages over ROS: sim -> agent (the sensor bundle), agent -> sim (the command)."""
        progress('stack', done[0], ticks)
        done[0] += 1
        stamp = cv.s_to_ns(world.time_s)
        for agent, out in transport.outputs.items():
            st = world.state(agent)
            c = out.tick.command
            t1 = time.perf_counter()
            cv.fill_sensor_bundle(bundle, stamp, done[0], st)
            cv.sensor_data_from_bundle(deserialize_message(serialize_message(bundle), SensorBundle), len(names))
            cmd = cv.joint_command_msg(stamp, c.names, c.position, c.velocity, c.effort, c.kp, c.kd)
            cv.joint_command_arrays(deserialize_message(serialize_message(cmd), JointCommandMsg), order)
            messages.append((time.perf_counter() - t1) * 1e3)

    loop.after_apply = messages_of_tick
    loop.run()
    times: dict[str, list[float]] = {'physics': loop.physics_ms, 'messages': messages}
    for agent, rows in loop.episode.timing.items():
        for i, name in enumerate(TIMING_NAMES):
            times[f'{agent} {name}'] = [r[i] for r in rows]
    return {k: percentiles_ms(v) for k, v in times.items() if v}


def bench_ros(duration_s: float, record: bool = False, realtime: bool = False) -> dict:
    """s1 with three processes (the launcher; lockstep, or ``realtime``; with or without the recorder): the run's
    real-time factor, its metrics' node timings and, per process, p50/p99 of each part of a tick
    (:mod:`coop_ros.node_timing`: ``<part>_ms``)."""
    import pathlib
    import tempfile

    from coop_ros.node_timing import PARTS
    from coop_sim.launcher import LaunchOptions, launch_scenario, timing_file
    from coop_sim.scenario import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp)
        mode = ('paced to the wall clock' if realtime else 'lockstep') + (', recorded' if record else '')
        print(f'  s1, three processes, {duration_s:.0f} s of sim time, {mode} ...', file=sys.stderr, flush=True)
        launch_scenario(load_scenario('s1'), out, LaunchOptions(duration_s=duration_s, record=record, realtime=realtime,
                                                                timeout_s=1800.0, timing=True))
        m = json.loads((out / 'metrics.json').read_text())
        processes = {}
        for name in ('sim', 'leader', 'follower'):
            path = timing_file(out, name)
            if path.exists():
                with np.load(path) as parts:
                    processes[name] = {f'{p}_ms': percentiles_ms(parts[p], ('p50', 'p99')) for p in PARTS}
        recorded = None
        if record and (out / 'run.mcap').exists():
            from coop_ros import mcap_io

            recorded = dict(mcap_io.scan(out / 'run.mcap').message_counts)
    metrics = {k: m.get(k) for k in ('completed', 'end_reason', 'sim_time_s', 'wall_time_s', 'realtime_factor',
                                     'realtime_slip_s', 'timing_ms')}
    return {'realtime_factor': m.get('realtime_factor'), 'realtime_slip_s': m.get('realtime_slip_s'),
            'record': record, 'realtime': realtime, 'processes': processes, 'recorded_counts': recorded,
            'metrics': metrics}


def bench_s1(duration_s: float) -> dict:
    """s1 with three processes in lockstep (the launcher, no recording): real-time factor and node timings."""
    return bench_ros(duration_s)['metrics']


def fmt_row(name: str, st: dict[str, float]) -> str:
    return f'{name:<34} {st["p50"]:8.3f} {st["p90"]:8.3f} {st["p99"]:8.3f} {st["max"]:8.3f}'
