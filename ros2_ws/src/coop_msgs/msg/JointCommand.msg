# Joint servo command for one agent, applied by the simulator at every physics step as
#   tau = effort + kp * (position - q) + kd * (velocity - qd)
# All arrays have the length of `name`. header.stamp is the sim time t_k the command answers.
std_msgs/Header header
string[] name
float64[] position   # rad, reference joint position q*
float64[] velocity   # rad/s, reference joint velocity qd*
float64[] effort     # N m, feed-forward torque
float64[] kp         # N m / rad, position gain
float64[] kd         # N m s / rad, velocity gain
bool open_hands     # the hands let go of the object (an abnormal pull on them); stays set once sent
