# One control tick of one robot's measurements: the sim's (or a robot's) one message per tick into its agent.
# Joint arrays follow the robot model's joint order (coop_control.robot_model.RobotModel.joint_names); no names
# travel per tick. header.stamp is the sim time t_k it was measured at; header.frame_id stays empty (positions are in the world frame).
# The standard topics (sensor_msgs/JointState, nav_msgs/Odometry, geometry_msgs/WrenchStamped for wrists and soles) are rebuilt from
# this message off the control path (coop_ros.conversions.standard_sensor_msgs).
std_msgs/Header header
uint64 tick                          # k: the control period it is sent in (t_k = k * control period; header.stamp is when it was measured, earlier when delayed on an impaired link)
float64[] joint_positions            # rad
float64[] joint_velocities           # rad/s
float64[3] base_position             # m, world frame
float64[4] base_orientation          # quaternion x y z w, base to world
float64[3] base_linear_velocity      # m/s, world frame
float64[3] base_angular_velocity     # rad/s, base frame
float64[6] wrench_left               # left wrist F/T sensor: force (N) then torque (N m), sensor frame; NaN: no reading
float64[6] wrench_right              # right wrist, as wrench_left
float64[6] sole_wrench_left          # left sole F/T sensor: the ground's force (N) then torque (N m) about the sole centre, sole frame
float64[6] sole_wrench_right         # right sole, as sole_wrench_left
