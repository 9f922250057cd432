"""sim_node: the MuJoCo world of a scenario, the only thing coupling the agents.

Publishes ``/clock``, per agent ``joint_states``, ``odom``, ``wrench/left``, ``wrench/right`` and the
ground-truth ``/object/pose``; applies each agent's ``joint_command`` as joint servos at every physics
step. Lockstep (default): publishes sensors stamped t_k, waits for a command stamped t_k from every
agent, then advances one control period. ``--realtime``: advances on the wall clock, holding the
last command. Ends at the scenario's duration, on a fall or on a lost grasp, and writes
``metrics.json`` (and ``timeseries.npz`` for the plots) into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import signal
import sys
import time

import mujoco
import numpy as np

from coop_sim.scenario import ScenarioError, load_scenario


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='sim_node',
        description='MuJoCo simulator node (robots, object, wrist F/T sensors, lockstep clock).',
    )
    p.add_argument('--scenario', default='s1', help='bundled scenario name (s1, ...) or a YAML path')
    p.add_argument('--out', type=pathlib.Path, default=None, help='directory for metrics.json and timeseries.npz')
    p.add_argument('--duration', type=float, default=None, help='override the scenario duration (s)')
    p.add_argument('--realtime', action='store_true', help='advance on the wall clock, holding the last command')
    p.add_argument('--startup-timeout', type=float, default=120.0,
                   help='wall seconds to wait for the first command of every agent (default 120)')
    p.add_argument('--command-timeout', type=float, default=2.0,
                   help='wall seconds without a command before an agent is declared unresponsive and its '
                        'servos hold the last command (default 2)')
    p.add_argument('--progress', type=float, default=1.0, help='print progress every N sim seconds (0: never)')
    return p


class SimNode:
    """Owns the world, the ROS node and the lockstep loop."""

    def __init__(self, args: argparse.Namespace):
        import rclpy
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from coop_msgs.msg import GaitState, JointCommand
        from coop_ros.conversions import JointOrder
        from coop_ros.qos import CONTROL_QOS, TELEMETRY_QOS
        from coop_sim.coop_world import CoopWorld

        self.args = args
        self.scenario = load_scenario(args.scenario)
        self.duration_s = args.duration if args.duration is not None else self.scenario.duration_s
        self.world = CoopWorld(self.scenario)
        self.node = rclpy.create_node('sim')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        n = self.node
        self.clock_pub = n.create_publisher(Clock, '/clock', CONTROL_QOS)
        self.object_pub = n.create_publisher(PoseStamped, '/object/pose', TELEMETRY_QOS)
        self.pubs = {}
        self.commands: dict[str, tuple[int, dict[str, np.ndarray]]] = {}
        self.gait: dict[str, list[tuple[float, float, float, float, float, float]]] = {}
        self.delta_p: dict[str, list[tuple[float, float, float]]] = {}
        self.order = JointOrder(self.world.robot_model.joint_names)
        self.rejected_commands = 0
        for agent in self.world.agents:
            self.pubs[agent] = {
                'joint_states': n.create_publisher(JointState, f'/{agent}/joint_states', CONTROL_QOS),
                'odom': n.create_publisher(Odometry, f'/{agent}/odom', CONTROL_QOS),
                'wrench/left': n.create_publisher(WrenchStamped, f'/{agent}/wrench/left', CONTROL_QOS),
                'wrench/right': n.create_publisher(WrenchStamped, f'/{agent}/wrench/right', CONTROL_QOS),
            }
            n.create_subscription(JointCommand, f'/{agent}/joint_command',
                                  lambda msg, a=agent: self._on_command(a, msg), CONTROL_QOS)
            n.create_subscription(GaitState, f'/{agent}/gait_state',
                                  lambda msg, a=agent: self._on_gait(a, msg), TELEMETRY_QOS)
            self.gait[agent] = []
            self.delta_p[agent] = []
        self._clock_msg = Clock()

    # ----------------------------------------------------------------------------- callbacks

    def _on_command(self, agent: str, msg) -> None:
        from coop_ros.conversions import joint_command_arrays, time_to_ns

        arrays = joint_command_arrays(msg, self.order)
        if arrays is None:
            self.rejected_commands += 1
            self.node.get_logger().warn(f'{agent}: malformed or non-finite joint command rejected',
                                        throttle_duration_sec=1.0)
            return
        self.commands[agent] = (time_to_ns(msg.header.stamp), arrays)

    def _on_gait(self, agent: str, msg) -> None:
        self.gait[agent].append((msg.mpc_solve_ms, msg.footstep_solve_ms, msg.wbc_solve_ms, msg.tick_ms,
                                 float(msg.status), float(msg.rejected_inputs)))
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.delta_p[agent].append((t, msg.delta_p.x, msg.delta_p.y))

    # ----------------------------------------------------------------------------- publishing

    def publish_sensors(self, stamp_ns: int) -> None:
        from geometry_msgs.msg import PoseStamped

        from coop_ros.conversions import joint_state_msg, ns_to_time, odometry_msg, wrench_msg

        stamp = ns_to_time(stamp_ns)
        self._clock_msg.clock = stamp
        self.clock_pub.publish(self._clock_msg)
        for agent in self.world.agents:
            st = self.world.state(agent)
            x, y, z, w = st.base_quat_xyzw
            rot = _quat_matrix_wxyz(w, x, y, z)
            pubs = self.pubs[agent]
            pubs['joint_states'].publish(joint_state_msg(stamp_ns, st.joint_names, st.joint_positions,
                                                         st.joint_velocities))
            pubs['odom'].publish(odometry_msg(stamp_ns, st.base_position_m, np.array([w, x, y, z]),
                                              rot.T @ st.base_linear_velocity_mps, st.base_angular_velocity_rps,
                                              child_frame_id=f'{agent}/pelvis'))
            left, right = self.world.noisy_wrist_wrenches(agent)
            pubs['wrench/left'].publish(wrench_msg(stamp_ns, left, f'{agent}/left_wrist'))
            pubs['wrench/right'].publish(wrench_msg(stamp_ns, right, f'{agent}/right_wrist'))
        pos, quat = self.world.object_pose()
        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = 'world'
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in pos)
        o = pose.pose.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in quat)
        self.object_pub.publish(pose)

    def apply_commands(self) -> None:
        from coop_sim.world import JointCommand

        names = self.world.robot_model.joint_names
        for agent, (_, c) in self.commands.items():
            self.world.apply_command(agent, JointCommand(names, c['position'], c['velocity'], c['effort'],
                                                         c['kp'], c['kd']))


def _quat_matrix_wxyz(w: float, x: float, y: float, z: float) -> np.ndarray:
    from coop_control.sensors import base_rotation

    return base_rotation(np.array([x, y, z, w]))


class RunLog:
    """Per-tick ground truth for the metrics and plots."""

    def __init__(self, world):
        self.world = world
        self.t: list[float] = []
        self.object: list[np.ndarray] = []
        self.com: dict[str, list[np.ndarray]] = {a: [] for a in world.agents}
        self.base: dict[str, list[np.ndarray]] = {a: [] for a in world.agents}
        self.hand_force: dict[str, float] = dict.fromkeys(world.agents, 0.0)
        self.landed: dict[str, list[tuple[float, float, float, int, float]]] = {a: [] for a in world.agents}
        self._contact: dict[str, np.ndarray] = {a: np.ones(2, dtype=bool) for a in world.agents}
        self._root_body = {a: world.model.body(f'{a}/pelvis').id if _has_body(world.model, f'{a}/pelvis')
                           else None for a in world.agents}

    def record(self) -> None:
        w, d = self.world, self.world.data
        self.t.append(w.time_s)
        pos, _ = w.object_pose()
        self.object.append(np.array([pos[0], pos[1], pos[2], w.object_yaw()]))
        for a in w.agents:
            st = w.state(a)
            body = self._root_body[a]
            self.com[a].append(d.subtree_com[body].copy() if body is not None else st.base_position_m)
            self.base[a].append(st.base_position_m.copy())
            self.hand_force[a] = max(self.hand_force[a], float(np.max(np.linalg.norm(st.wrist_force_n, axis=1))))
            for k in range(2):
                if st.foot_contact[k] and not self._contact[a][k]:
                    g = w.robots[a].foot_geoms[k]
                    xmat = d.geom_xmat[g].reshape(3, 3)
                    self.landed[a].append((float(d.geom_xpos[g][0]), float(d.geom_xpos[g][1]),
                                           math.atan2(xmat[1, 0], xmat[0, 0]), k, w.time_s))
            self._contact[a] = st.foot_contact.copy()


def _has_body(model, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def fallen(world, agent: str, nominal_base_height_m: float) -> bool:
    st = world.state(agent)
    x, y, z, w = st.base_quat_xyzw
    up_z = 1 - 2 * (x * x + y * y)     # z component of the base z axis
    return bool(st.base_position_m[2] < 0.7 * nominal_base_height_m or up_z < math.cos(math.radians(45)))


def run(args: argparse.Namespace) -> int:
    import rclpy

    from coop_ros.conversions import s_to_ns
    from coop_sim.metrics import (
        follower_velocity_rmse_mps,
        min_obstacle_clearance_m,
        object_path_rmse_m,
        percentiles_ms,
    )

    rclpy.init()
    sim = SimNode(args)
    world, scenario = sim.world, sim.scenario
    log = RunLog(world)
    nominal_base_z = float(world.robot_model.q_standing[2])
    fallen_flags = dict.fromkeys(world.agents, False)
    unresponsive: set[str] = set()
    stop = {'now': False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    signal.signal(signal.SIGINT, lambda *_: stop.update(now=True))
    wall_start = time.monotonic()
    sim_wall_start = None
    dt = world.control_period_s
    steps = int(round(sim.duration_s / dt))
    reason = 'completed'
    next_progress = args.progress
    try:
        for k in range(steps):
            stamp_ns = s_to_ns(k * dt)
            log.record()
            sim.publish_sensors(stamp_ns)
            if args.realtime:
                target = (sim_wall_start or time.monotonic()) + k * dt
                if sim_wall_start is None:
                    sim_wall_start = time.monotonic()
                while time.monotonic() < target and not stop['now']:
                    sim.executor.spin_once(timeout_sec=max(0.0, target - time.monotonic()))
            else:
                wait_start = last_publish = time.monotonic()
                limit = args.startup_timeout if k == 0 else args.command_timeout
                while not stop['now']:
                    waiting = [a for a in world.agents
                               if a not in unresponsive and sim.commands.get(a, (-1,))[0] != stamp_ns]
                    if not waiting:
                        break
                    sim.executor.spin_once(timeout_sec=0.01)
                    now = time.monotonic()
                    if now - last_publish > 0.5:        # discovery races: sensors are idempotent, resend
                        sim.publish_sensors(stamp_ns)
                        last_publish = now
                    if now - wait_start > limit:
                        if k == 0:
                            reason = f'no first command from {", ".join(waiting)} within {limit:.0f} s'
                            stop['now'] = True
                        else:
                            sim.node.get_logger().error(
                                f'{", ".join(waiting)}: no command for {limit} s; servos hold the last command')
                            unresponsive.update(waiting)
                if sim_wall_start is None:
                    sim_wall_start = time.monotonic()
            if stop['now']:
                reason = reason if reason != 'completed' else 'interrupted'
                break
            sim.apply_commands()
            world.step()
            for a in world.agents:
                fallen_flags[a] = fallen_flags[a] or fallen(world, a, nominal_base_z)
            grasp = world.grasp_status()
            if any(fallen_flags.values()):
                reason = 'fall: ' + ', '.join(a for a, f in fallen_flags.items() if f)
                break
            if not grasp.kept:
                reason = f'grasp lost (hand error {grasp.max_error_m:.3f} m)'
                break
            if args.progress and world.time_s + 1e-9 >= next_progress:
                wall = time.monotonic() - (sim_wall_start or wall_start)
                rtf = world.time_s / max(wall, 1e-9)
                print(f'sim t={world.time_s:6.2f}/{sim.duration_s:.1f} s  realtime factor {rtf:.2f}',
                      file=sys.stderr, flush=True)
                next_progress += args.progress
        log.record()
    finally:
        wall_time = time.monotonic() - (sim_wall_start or wall_start)
        completed = reason == 'completed'
        t = np.array(log.t)
        obj = np.array(log.object)
        metrics = {
            'scenario': scenario.name,
            'completed': completed,
            'end_reason': reason,
            'fallen': fallen_flags,
            'grasp_kept': not world.grasp_lost,
            'sim_time_s': float(world.time_s),
            'wall_time_s': float(wall_time),
            'realtime_factor': float(world.time_s / max(wall_time, 1e-9)),
            'object_path_rmse_m': object_path_rmse_m(t, obj[:, :2], scenario) if len(t) else None,
            'unresponsive_agents': sorted(unresponsive),
            'rejected_commands': sim.rejected_commands,
        }
        if 'follower' in world.agents and len(t) > 1:
            base = np.array(log.base['follower'])
            metrics['follower_velocity_rmse_mps'] = follower_velocity_rmse_mps(t, base[:, :2], scenario, base[0, :2])
            metrics['follower_base_displacement_m'] = (base[-1, :2] - base[0, :2]).tolist()
            metrics['max_follower_hand_force_n'] = log.hand_force['follower']
        if scenario.obstacles:
            foot = world.robot_model.foot_box_size_m
            clearances = {a: min_obstacle_clearance_m([p[:3] for p in log.landed[a]], scenario.obstacles_for(a)
                                                     or scenario.obstacles, foot[0], foot[1])
                          for a in world.agents}
            values = [v for v in clearances.values() if v is not None]
            metrics['min_obstacle_clearance_m'] = min(values) if values else None
            metrics['obstacle_clearance_by_agent_m'] = clearances
        timing = {}
        for a, rows in sim.gait.items():
            if rows:
                arr = np.array(rows)
                timing[a] = {name: {k: v for k, v in percentiles_ms(arr[:, i]).items() if k in ('p50', 'p99')}
                             for i, name in enumerate(('mpc', 'footsteps', 'wbc', 'tick'))}
        metrics['timing_ms'] = timing
        metrics['landed_footsteps'] = {a: len(v) for a, v in log.landed.items()}
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            (args.out / 'metrics.json').write_text(json.dumps(_json_safe(metrics), indent=2))
            np.savez_compressed(
                args.out / 'timeseries.npz', t=t, object=obj,
                **{f'com_{a}': np.array(v) for a, v in log.com.items()},
                **{f'base_{a}': np.array(v) for a, v in log.base.items()},
                **{f'landed_{a}': np.array(v).reshape(-1, 5) for a, v in log.landed.items()},
                **{f'delta_p_{a}': np.array(v).reshape(-1, 3) for a, v in sim.delta_p.items()},
                reference=np.array([scenario.reference_pose(ti) for ti in t]).reshape(-1, 3),
                commanded_velocity=np.array([scenario.velocity_at(ti) for ti in t]).reshape(-1, 3),
            )
        print(f'sim_node: {reason}; sim {world.time_s:.2f} s in {wall_time:.1f} s wall '
              f'(realtime factor {metrics["realtime_factor"]:.2f})', file=sys.stderr)
        sim.node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _json_safe(value):
    """NaN and infinities become null (strict JSON readers reject them)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'sim_node: {exc}', file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print('sim_node: --duration must be a positive number of seconds', file=sys.stderr)
        return 2
    return run(args)


if __name__ == '__main__':
    sys.exit(main())
