# Paper, Simulation 1: table carried in a straight line; the leader changes speed
# 0.05 -> 0.10 -> 0.05 m/s, 10 s each (object frame: x from the follower to the leader).
name: s1_straight_speed_change
object: {kind: table, mass: 10.0}
duration: 30.0
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.05, 0.0, 0.0]
    - [10.0, 0.10, 0.0, 0.0]
    - [20.0, 0.05, 0.0, 0.0]
seed: 0
