"""coop_msgs over real rclpy: in one process, across processes, and content preserved."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import rclpy
from conftest import spin_until


def _joint_command():
    from coop_msgs.msg import JointCommand

    msg = JointCommand()
    msg.header.stamp.sec = 12
    msg.header.stamp.nanosec = 340_000_000
    msg.header.frame_id = 'leader'
    msg.name = ['left_hip_pitch_joint', 'left_knee_joint', 'right_ankle_roll_joint']
    msg.position = [-0.35, 0.7, 0.0]
    msg.velocity = [0.1, -0.2, 0.3]
    msg.effort = [12.5, -40.0, 1.25]
    msg.kp = [100.0, 150.0, 40.0]
    msg.kd = [2.0, 3.0, 1.0]
    return msg


def _gait_state():
    from coop_msgs.msg import GaitState

    msg = GaitState()
    msg.header.stamp.sec = 3
    msg.com.x, msg.com.y, msg.com.z = 0.1, -0.02, 0.64
    msg.com_velocity.x = 0.05
    msg.zmp.x, msg.zmp.y = 0.08, -0.1
    msg.dcm.x = 0.12
    msg.disturbance_estimate.y = -0.3
    msg.delta_p.x, msg.delta_p.y = 0.03, 0.2
    msg.delta_theta = -0.05
    msg.average_hand_error.x = 0.01
    msg.support_foot = GaitState.SUPPORT_RIGHT
    msg.status = GaitState.STATUS_FALLBACK
    msg.mpc_solve_ms = 0.7
    msg.footstep_solve_ms = 2.5
    msg.wbc_solve_ms = 0.4
    msg.tick_ms = 2.1
    msg.rejected_inputs = 7
    msg.solver_failures = 2
    return msg


def test_two_nodes_exchange_joint_command_and_gait_state(rclpy_context, executor):
    from coop_msgs.msg import GaitState, JointCommand

    pub_node = rclpy.create_node('test_publisher', context=rclpy_context)
    sub_node = rclpy.create_node('test_subscriber', context=rclpy_context)
    executor.add_node(pub_node)
    executor.add_node(sub_node)
    received: dict[str, object] = {}
    sub_node.create_subscription(JointCommand, '/leader/joint_command', lambda m: received.setdefault('jc', m), 10)
    sub_node.create_subscription(GaitState, '/leader/gait_state', lambda m: received.setdefault('gs', m), 10)
    jc_pub = pub_node.create_publisher(JointCommand, '/leader/joint_command', 10)
    gs_pub = pub_node.create_publisher(GaitState, '/leader/gait_state', 10)
    sent_jc, sent_gs = _joint_command(), _gait_state()

    def publish_and_check() -> bool:
        jc_pub.publish(sent_jc)
        gs_pub.publish(sent_gs)
        return 'jc' in received and 'gs' in received

    spin_until(executor, publish_and_check, 10.0, 'JointCommand and GaitState')
    assert received['jc'] == sent_jc
    assert received['gs'] == sent_gs
    assert received['gs'].status == GaitState.STATUS_FALLBACK


PUBLISHER_SCRIPT = textwrap.dedent(
    '''
    import sys, time
    import rclpy
    from coop_msgs.msg import Footstep, FootstepPlan
    rclpy.init()
    node = rclpy.create_node('footstep_publisher_process')
    pub = node.create_publisher(FootstepPlan, '/follower/footstep_plan', 10)
    msg = FootstepPlan()
    msg.header.frame_id = 'world'
    for j in range(3):
        s = Footstep()
        s.x, s.y, s.theta = 0.1 * j, (-1) ** j * 0.1, 0.01 * j
        s.foot = Footstep.LEFT if j % 2 else Footstep.RIGHT
        s.t_start, s.duration = 0.6 * j, 0.6
        msg.steps.append(s)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.05)
    '''
)


def test_message_crosses_process_boundary(rclpy_context, executor):
    from coop_msgs.msg import Footstep, FootstepPlan

    node = rclpy.create_node('test_listener', context=rclpy_context)
    executor.add_node(node)
    got: list[FootstepPlan] = []
    node.create_subscription(FootstepPlan, '/follower/footstep_plan', got.append, 10)
    proc = subprocess.Popen([sys.executable, '-c', PUBLISHER_SCRIPT])
    try:
        spin_until(executor, lambda: bool(got), 20.0, 'a FootstepPlan from the other process')
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    plan = got[0]
    assert [s.foot for s in plan.steps] == [Footstep.RIGHT, Footstep.LEFT, Footstep.RIGHT]
    assert [round(s.x, 6) for s in plan.steps] == [0.0, 0.1, 0.2]
    assert plan.steps[2].t_start == 1.2



def test_the_roles_status_values_are_the_gait_state_constants():
    from coop_control import carrier_role
    from coop_msgs.msg import GaitState

    for name in ('STATUS_OK', 'STATUS_FALLBACK', 'STATUS_HOLD', 'STATUS_LET_GO'):
        assert getattr(carrier_role, name) == getattr(GaitState, name), name
