"""coop_ros.wait_loop.WaitLoop over real DDS: every queued message of every subscription is delivered once, in
publish order, with its message info where the callback asks for it; subscriptions made later join on refresh."""

from __future__ import annotations

import time

from std_msgs.msg import Int32, String

from coop_ros.qos import CONTROL_QOS
from coop_ros.wait_loop import WaitLoop


def _spin_until(loop: WaitLoop, predicate, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, 'messages did not arrive'
        loop.spin_once(0.05)


def test_wait_loop_delivers_every_message_once_with_its_info(rclpy_context):
    import rclpy

    node = rclpy.create_node('wait_loop_sub', context=rclpy_context, start_parameter_services=False)
    pub_node = rclpy.create_node('wait_loop_pub', context=rclpy_context, start_parameter_services=False)
    try:
        ints, infos, strings = [], [], []
        node.create_subscription(Int32, 'numbers', lambda msg, info: (ints.append(msg.data), infos.append(info)),
                                 CONTROL_QOS)
        loop = WaitLoop(node)
        pub = pub_node.create_publisher(Int32, 'numbers', CONTROL_QOS)
        _spin_until(loop, lambda: pub.get_subscription_count() > 0)
        for k in range(5):
            pub.publish(Int32(data=k))
        _spin_until(loop, lambda: len(ints) >= 5)
        assert loop.spin_once(0.1) == 0                     # nothing delivered twice
        assert ints == [0, 1, 2, 3, 4]
        assert all(0 < info['source_timestamp'] <= time.time_ns() for info in infos)
        node.create_subscription(String, 'words', strings.append, CONTROL_QOS)     # message only
        loop.refresh()
        words = pub_node.create_publisher(String, 'words', CONTROL_QOS)
        _spin_until(loop, lambda: words.get_subscription_count() > 0)
        words.publish(String(data='late'))
        pub.publish(Int32(data=5))
        _spin_until(loop, lambda: strings and len(ints) == 6)
        assert [s.data for s in strings] == ['late'] and ints[-1] == 5
        loop.destroy()
    finally:
        node.destroy_node()
        pub_node.destroy_node()
