"""leader_node: the leader agent: task -> footsteps -> IS-MPC -> whole-body QP, with stiff hands.

The task is the scenario's ``velocity_profile`` (the leader may read the scenario file), or, with
``--task-topic``, the latest ``geometry_msgs/Twist`` on ``/leader/cmd_vel`` (object frame: vx, vy,
yaw rate; zero until one arrives).
"""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='leader_node',
        description='Leader agent: task -> footsteps -> IS-MPC -> whole-body QP.',
    )
    p.add_argument('--scenario', default='s1', help='bundled scenario name or YAML path (its velocity profile)')
    p.add_argument('--task-topic', action='store_true', help='take the task from /leader/cmd_vel instead')
    p.add_argument('--robot', default='g1', help='robot model (default g1)')
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'leader_node: {exc}', file=sys.stderr)
        return 2
    import numpy as np
    import rclpy
    from geometry_msgs.msg import Twist

    from coop_control.follower_planner import Obstacle
    from coop_control.leader_role import LeaderRole
    from coop_control.robot_model import load_robot
    from coop_ros.agent_node import AgentNode, spin_agent
    from coop_ros.qos import CONTROL_QOS
    from coop_sim.coop_world import stance_distance_m

    rclpy.init()
    robot = load_robot(args.robot)
    latest = {'twist': (0.0, 0.0, 0.0)}
    task = (lambda t: latest['twist']) if args.task_topic else scenario.velocity_at
    lift = scenario.lift_at if scenario.leader.lift_profile and not args.task_topic else None
    obstacles = [Obstacle(**o) for o in scenario.planner_map('leader')]      # the leader's own map
    role = LeaderRole(robot, task, np.array([stance_distance_m(robot), 0.0]), lift=lift, obstacles=obstacles)
    node = AgentNode('leader', 'leader', role, robot.joint_names)
    if args.task_topic:
        def on_twist(msg: Twist) -> None:
            latest['twist'] = (msg.linear.x, msg.linear.y, msg.angular.z)

        node.create_subscription(Twist, 'cmd_vel', on_twist, CONTROL_QOS)
    node.get_logger().info(f'leader ready ({robot.name}, task from '
                           f'{"/leader/cmd_vel" if args.task_topic else scenario.name})')
    return spin_agent(node)


if __name__ == '__main__':
    sys.exit(main())
