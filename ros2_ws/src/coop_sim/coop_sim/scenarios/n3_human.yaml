# A human leads two robot followers: compliant human hands (as in h1) at the long table's front edge,
# two followers side by side at its back edge (0.25 m either side of the middle), each in its own process
# and told nothing of the others. The human takes one carrier's share of the 18 kg table, waits 1 s,
# then walks at the paper's slow speed, 0.05 m/s, for 14 s. With sim_node a geometry_msgs/Twist on
# /human/cmd_vel (scripts/teleop.sh human) takes over from the profile.
name: n3_human
object: {kind: long_table, mass: 18.0}
duration: 15.0
carriers:
  - {role: leader, grasp: {edge: front}}
  - {role: follower, grasp: {edge: back, at: 0.25}}
  - {role: follower, grasp: {edge: back, at: -0.25}}
leader:
  kind: human
  velocity_profile:
    - [0.0, 0.0, 0.0, 0.0]
    - [1.0, 0.05, 0.0, 0.0]
  human: {stiffness: 400.0, damping: 60.0}
seed: 0
