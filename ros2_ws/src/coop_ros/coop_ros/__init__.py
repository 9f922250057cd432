"""coop_ros: the ROS 2 edge shared by every node (message conversion, QoS, agent node skeleton)."""
