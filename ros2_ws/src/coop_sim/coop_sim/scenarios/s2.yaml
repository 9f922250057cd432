# Paper, Simulation 2 (Fig. 6): the table carried along a complex path of rectilinear, lateral,
# diagonal and curved segments that keeps it clear of obstacles in the workspace. The paper gives no
# numbers for the path; this one is sized for the G1 (stance centres 0.75 m either side of the table
# centre) and stays within the speeds that work for this robot (<= 0.08 m/s, lateral 0.05 m/s, yaw rate
# 0.05 rad/s, i.e. 43 degrees over the curve). Object frame: x from the follower to the leader.
#   0-10 s  straight, 0.08 m/s               (a box stands ahead at x = 2.5)
#  10-20 s  lateral, 0.05 m/s to the left    (sidestep the box)
#  20-30 s  diagonal, (0.06, 0.04) m/s
#  30-45 s  curve, 0.07 m/s at 0.05 rad/s
#  45-60 s  straight, 0.08 m/s
# Obstacles are known to both robots' footstep planners (each gets its own map); the path was laid out
# around them, as the paper's leader task was.
name: s2_complex_path
object: {kind: table, mass: 10.0}
duration: 60.0
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.08, 0.0, 0.0]
    - [10.0, 0.0, 0.05, 0.0]
    - [20.0, 0.06, 0.04, 0.0]
    - [30.0, 0.07, 0.0, 0.05]
    - [45.0, 0.08, 0.0, 0.0]
obstacles:
  - {kind: box, x: 2.5, y: -0.1, size: [0.4, 0.6, 0.9]}
  - {kind: cylinder, x: 1.0, y: 1.3, radius: 0.15, height: 0.3}
  - {kind: cylinder, x: 2.4, y: 2.1, radius: 0.2, height: 0.4}
seed: 0
