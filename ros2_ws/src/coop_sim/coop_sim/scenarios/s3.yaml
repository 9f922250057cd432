# Paper, Simulation 3 (Fig. 7): a long bar carried by the handles at its two ends along a curved path.
# The paper's HRP-4s hold one vertical handle with both hands, so the follower's hand projections
# coincide and its transportation axis is the degenerate one (Fig. 3, right). Changed here: the G1's
# grasp posture is the same for every object (hands 0.20 m apart, ARCHITECTURE "Robot"), so the
# follower's hands hold the bar's end side by side and the axis stays the regular construction; the
# degenerate case is covered by the follower planner's unit tests only (see the issue note).
# Path sized for the G1: 5 s straight at 0.07 m/s, a 25 s curve at 0.06 rad/s (86 degrees, radius
# 1.2 m), 10 s straight. No obstacles.
name: s3_bar_curve
object: {kind: bar, mass: 10.0}
duration: 40.0
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.07, 0.0, 0.0]
    - [5.0, 0.07, 0.0, 0.06]
    - [30.0, 0.07, 0.0, 0.0]
seed: 0
