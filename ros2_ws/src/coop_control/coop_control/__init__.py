"""coop_control: the paper's algorithms, free of ROS.

Every module here is plain numpy / Pinocchio / ProxSuite / CasADi; nothing imports rclpy,
so the maths can be unit-tested and reused outside ROS.
"""
