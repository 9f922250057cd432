# Three carriers: a long table (2.4 x 0.8 m, 15 kg) with the leader at its front edge and two followers
# side by side at its back edge (0.25 m either side of the middle). Each follower runs the paper's follower
# unchanged in its own process (/follower_1, /follower_2): it feels only its own wrists.
# The front carries half the weight whatever the layout: the leader alone bears 7.5 kg, the edge of what
# one G1 carries here (at 18 kg the leader is pushed aside and the table yaws off its path).
# Each follower turns about the table's middle, 1.2 m beyond its grasp (FollowerPlannerParams
# pivot_regular_grasp): turning about its own feet, as in the paper, it trails inside the curve like a
# trailer, and the table's yaw lags the reference by 0.45 rad at the end of the turn (path RMSE 0.37 m).
# Their lateral admittance is stiffer than the paper's (K_y 60 N/m, not 20): the back end of a 2.4 m table
# is swung round by the followers' hands alone (the leader's two stiff hands, 0.2 m apart, hold the yaw with
# 10 N m/rad); with K_y 20 the turn lags 0.15 rad at its end (path RMSE 0.19 m in process, 0.14 with 60).
# Each follower's whole-body QP holds its hands stiffer than two carriers need (wbc w_hand 200, over the closed
# loop's 20): through the 90-degree turn soft hands let the table's yaw lag 0.2 rad (path RMSE over three
# processes 0.20-0.22 m at 20, 0.130 at 100, 0.104 at 200; the open loop 0.118). Not every carrier's default: in
# the two-robot Monte Carlo stiff-handed followers fall under the heaviest tables (14 of 20 carried at 100).
# Object frame: x from the followers to the leader.
#    0-24 s  straight with the paper's speed changes, 0.05 -> 0.10 -> 0.05 m/s, 8 s each
#   24-32 s  lateral, 0.04 m/s to the left
#   32-84 s  a 90-degree turn to the left: 0.06 m/s at 0.03 rad/s (the back carriers, 1.4 m behind the
#            centre, sidestep at 0.042 m/s)
name: n3_long_table
object: {kind: long_table, mass: 15.0}
duration: 88.0
carriers:
  - {role: leader, grasp: {edge: front}}
  - {role: follower, grasp: {edge: back, at: 0.25}, admittance: {stiffness: [20.0, 60.0, 100.0]},
     planner: {pivot_regular_grasp: true, pivot_beyond_grasp_m: 1.2}, wbc: {w_hand: 200.0}}
  - {role: follower, grasp: {edge: back, at: -0.25}, admittance: {stiffness: [20.0, 60.0, 100.0]},
     planner: {pivot_regular_grasp: true, pivot_beyond_grasp_m: 1.2}, wbc: {w_hand: 200.0}}
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.05, 0.0, 0.0]
    - [8.0, 0.10, 0.0, 0.0]
    - [16.0, 0.05, 0.0, 0.0]
    - [24.0, 0.0, 0.04, 0.0]
    - [32.0, 0.06, 0.0, 0.03]
    - [84.36, 0.06, 0.0, 0.0]
seed: 0
