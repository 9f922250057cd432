"""QoS profiles of the stack: every control-loop topic is reliable so lockstep never loses a tick."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CONTROL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
"""Sensors, commands and clock: reliable, keep the last 10."""

TELEMETRY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
"""Footstep plans, gait state, object pose (recorded; not on the control path)."""

SAMPLED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
"""A reader that only samples a stream now and then (the teleop's status line): the latest message, never acked."""
