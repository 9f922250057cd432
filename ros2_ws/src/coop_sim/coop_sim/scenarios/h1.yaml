# A human in place of the leader (design card): compliant human hands on the leader-side handles of the
# table: the human waits 1 s (the follower stands up to the load and starts stepping), then walks at the
# paper's slow speed, 0.05 m/s, for 14 s (at 0.10 m/s the follower falls).
# The follower runs unchanged and is not told. With sim_node, a geometry_msgs/Twist on /human/cmd_vel
# (scripts/teleop.sh human) takes over from the profile.
name: h1_human_leader_table
object: {kind: table, mass: 10.0}
duration: 15.0
leader:
  kind: human
  velocity_profile:
    - [0.0, 0.0, 0.0, 0.0]
    - [1.0, 0.05, 0.0, 0.0]
  human: {stiffness: 400.0, damping: 60.0}
seed: 0
