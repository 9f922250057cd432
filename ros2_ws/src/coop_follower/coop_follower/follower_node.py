"""follower_node: the follower agent (Sect. V): wrist forces -> admittance -> reactive footsteps -> IS-MPC -> WBC.

It reads nothing but ``/follower/*`` sensors and ``/clock``: no task, no scenario, no object pose.
Its own parameters (admittance gains, the obstacles of its own map) come from a YAML file of
its own (``--params``), never from the leader's scenario.

YAML (all keys optional)::

    admittance: {stiffness_npm: [20, 20, 100], damping_nspm: [50, 50, 150], mass_kg: [5, 5, 5]}
    planner: {kp: [1.0, 1.2], ...}            # FollowerPlannerParams
    obstacles: [{x: 2.0, y: -0.6, radius_m: 0.15}]
"""

from __future__ import annotations

import argparse
import pathlib
import sys


def build_parser() -> argparse.ArgumentParser:
    from coop_control.agent import add_mpc_state_argument
    from coop_ros.agent_node import add_control_timer_argument, add_timing_argument

    p = argparse.ArgumentParser(
        prog='follower_node',
        description='Follower agent: wrist forces -> admittance -> reactive footsteps -> IS-MPC -> WBC.',
    )
    p.add_argument('--params', type=pathlib.Path, default=None, help="the follower's own YAML parameters")
    p.add_argument('--robot', default='g1', help='robot model (default g1)')
    p.add_argument('--namespace', default='follower', help='ROS namespace (default follower)')
    add_timing_argument(p)
    add_control_timer_argument(p)
    add_mpc_state_argument(p)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from coop_control.follower_config import load_follower_config
    from coop_control.params import ParameterError

    try:
        config = load_follower_config(args.params)
    except ParameterError as exc:
        print(f'follower_node: {exc}', file=sys.stderr)
        return 2
    import rclpy

    from coop_control.robot_model import load_robot
    from coop_ros.agent_node import AgentNode, spin_agent
    from coop_ros.node_timing import NodeTiming

    rclpy.init()
    robot = load_robot(args.robot)
    role = config.role(robot)
    if args.mpc_state:
        role.agent.set_mpc_state(args.mpc_state)
    node = AgentNode('follower', args.namespace, role, robot.joint_names, NodeTiming(args.timing),
                     control_timer=args.control_timer)
    node.get_logger().info(f'follower ready ({robot.name}, {len(config.obstacles)} obstacles in its own map, '
                           f'IS-MPC from the {role.agent.p.mpc_state} state)')
    return spin_agent(node)


if __name__ == '__main__':
    sys.exit(main())
