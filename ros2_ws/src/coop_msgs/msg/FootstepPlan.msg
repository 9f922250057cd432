# The current support foot (steps[0]) followed by the planned footsteps.
std_msgs/Header header
Footstep[] steps
