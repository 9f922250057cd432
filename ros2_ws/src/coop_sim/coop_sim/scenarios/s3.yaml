# Paper, Simulation 3 (Fig. 7): a long bar carried by the handles at its two ends along a curved path.
# As in the paper, each robot holds one vertical handle with both hands (object.grasp: one_handle: the G1's
# arms reach one point 0.22 m ahead, hands 8 cm apart vertically), so the follower's hand projections
# coincide and its transportation axis is the degenerate one (Fig. 3, right): the line from F's origin
# to the hands' point P. Forces at one point carry no yaw moment: the follower turns about a pivot
# beyond P (FollowerPlannerParams.pivot_beyond_grasp_m, default 0.5 m; the hands hold the bar 0.53 m
# from its middle) instead of F's origin, or it trails inside the curve. Measured in process: completed, path RMSE
# 0.115 m (0.20 with the paper's rotation about F's origin; side by side, object.grasp: side_by_side, 0.105).
# Path sized for the G1: 5 s straight at 0.07 m/s, a 25 s curve at 0.06 rad/s (86 degrees, radius
# 1.2 m), 10 s straight. No obstacles.
name: s3_bar_curve
object: {kind: bar, mass: 10.0, grasp: one_handle}
duration: 40.0
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.07, 0.0, 0.0]
    - [5.0, 0.07, 0.0, 0.06]
    - [30.0, 0.07, 0.0, 0.0]
seed: 0
