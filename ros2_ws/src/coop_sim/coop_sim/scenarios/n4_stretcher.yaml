# Four carriers: a stretcher (a 2.0 x 0.6 m bed on two poles, a 0.9 m transverse handle bar at each end,
# 16 kg) held at its handle bars, two carriers at each end 0.25 m either side of the middle: the leader
# and follower_1 at the front (the leader on the object's left), follower_2 and follower_3 at the back.
# A low cylinder (4 cm high: the stretcher passes over it) stands beside the right-hand carriers' feet;
# only the followers on that side (follower_1, follower_3) have it on their own maps, and their footstep
# planners keep their feet out of it as follower_3 walks past (about t = 22 s).
# Every follower turns about the stretcher's middle, 1.1 m beyond its grasp (pivot_regular_grasp, as in
# n3_long_table).
# Each follower's hands are as stiff as n3_long_table's (wbc w_hand 200): path RMSE over three processes 0.164 m at 50,
# 0.152 at 100, 0.125 at 200 (the open loop 0.139; at the closed loop's 20, 0.161).
# Object frame: x from the back to the front.
#    0-30 s  straight, 0.06 m/s
#   30-60 s  curve to the left, 0.06 m/s at 0.025 rad/s (43 degrees)
name: n4_stretcher
object: {kind: stretcher, mass: 16.0}
duration: 62.0
carriers:
  - {role: leader, grasp: {handle: front, at: -0.25}}
  - {role: follower, grasp: {handle: front, at: 0.25}, planner: {pivot_regular_grasp: true, pivot_beyond_grasp_m: 1.1},
     wbc: {w_hand: 200.0}}
  - {role: follower, grasp: {handle: back, at: 0.25}, planner: {pivot_regular_grasp: true, pivot_beyond_grasp_m: 1.1},
     wbc: {w_hand: 200.0}}
  - {role: follower, grasp: {handle: back, at: -0.25}, planner: {pivot_regular_grasp: true, pivot_beyond_grasp_m: 1.1},
     wbc: {w_hand: 200.0}}
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.06, 0.0, 0.0]
    - [30.0, 0.06, 0.0, 0.025]
    - [60.0, 0.06, 0.0, 0.0]
obstacles:
  - {kind: cylinder, x: 0.1, y: -0.45, radius: 0.06, height: 0.04, known_to: [follower_1, follower_3]}
seed: 0
