"""leader_node: the leader agent: task -> footsteps -> IS-MPC -> whole-body QP, with stiff hands.

Its parameters come from a YAML file of its own (``--params``, :class:`coop_control.task.LeaderParams`):
the task (velocity and lift profiles), the distance from its stance centre to the object centre, and
the obstacles of its own map. With ``--task-topic`` the task is the latest ``geometry_msgs/Twist`` on
``/leader/cmd_vel`` instead (object frame: vx, vy, yaw rate; zero until one arrives; no lift).

YAML::

    stance_distance_m: 0.7
    stance_lateral_m: 0.0                     # optional: the stance centre's offset to the object's left
    task: {velocity_profile: [[0.0, 0.05, 0.0, 0.0]], lift_profile: [[0.0, 0.0], [5.0, 0.1]]}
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
        prog='leader_node',
        description='Leader agent: task -> footsteps -> IS-MPC -> whole-body QP.',
    )
    p.add_argument('--params', type=pathlib.Path, required=True, help="the leader's own YAML parameters")
    p.add_argument('--task-topic', action='store_true', help='take the task from /leader/cmd_vel instead')
    p.add_argument('--robot', default='g1', help='robot model (default g1)')
    add_timing_argument(p)
    add_control_timer_argument(p)
    add_mpc_state_argument(p)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from coop_control.params import ParameterError
    from coop_control.task import LeaderParams

    try:
        params = LeaderParams.from_yaml(args.params)
    except ParameterError as exc:
        print(f'leader_node: {exc}', file=sys.stderr)
        return 2
    import rclpy
    from geometry_msgs.msg import Twist

    from coop_control.leader_role import LeaderRole
    from coop_control.robot_model import load_robot
    from coop_ros.agent_node import AgentNode, spin_agent
    from coop_ros.node_timing import NodeTiming
    from coop_ros.qos import CONTROL_QOS

    rclpy.init()
    robot = load_robot(args.robot)
    latest = {'twist': (0.0, 0.0, 0.0)}
    task = params.task
    velocity = (lambda t: latest['twist']) if args.task_topic else task.velocity_at
    lift = task.lift_at if task.lift_profile and not args.task_topic else None
    role = LeaderRole(robot, velocity, params.stance_in_object_xy, lift=lift,
                      obstacles=params.obstacles, feel=params.feel)
    if args.mpc_state:
        role.agent.set_mpc_state(args.mpc_state)
    node = AgentNode('leader', 'leader', role, robot.joint_names, NodeTiming(args.timing),
                     control_timer=args.control_timer)
    if args.task_topic:
        def on_twist(msg: Twist) -> None:
            latest['twist'] = (msg.linear.x, msg.linear.y, msg.angular.z)

        node.create_subscription(Twist, 'cmd_vel', on_twist, CONTROL_QOS)
    node.get_logger().info(f'leader ready ({robot.name}, task from '
                           f'{"/leader/cmd_vel" if args.task_topic else args.params}, '
                           f'{len(params.obstacles)} obstacles in its own map)')
    return spin_agent(node)


if __name__ == '__main__':
    sys.exit(main())
