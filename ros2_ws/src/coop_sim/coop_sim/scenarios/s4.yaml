# Paper, Simulation 4 (Figs. 8, 9): the robots stand on opposite sides of a tall obstacle whose height
# varies, with a protrusion in the middle; the leader walks sideways and lifts the bar to pass over the
# protrusion (lift_profile: the leader raises its hand rest positions; the follower only feels it and
# follows through its vertical admittance, lowered to K_z = 10 N/m as in the paper). A low cylinder on
# the follower's side obstructs its feet: its reactive footstep planner (it alone maps the cylinder)
# must step around it (Fig. 9).
# Sized for the G1 (hands 0.80 m above the soles, bar radius 0.025 m, so its underside is at 0.775 m):
#   wall 0.2 m thick under the middle of the bar, 0.65 m high, with a 0.5 m long protrusion 0.84 m high
#   (0.065 m above the unlifted bar); sideways at 0.04 m/s for 50 s (2.0 m); lift 0 -> 0.14 m over
#   5-15 s, held while the bar crosses the protrusion (about 21-38 s with the follower's lag), lowered
#   to 0 over 40-46 s (with a 0.12 m lift the bar cleared the protrusion by 0.016 m, with 0.14 m 0.029 m).
#   The low cylinder (r 0.08 m, 0.04 m high) stands at (-1.0, 0.6), just behind the follower's feet
#   (nominally at x = -0.75, drifting back a few cm): its planner circle (radius + 0.12 m margin, the
#   foot's half-diagonal and a bit) reaches x = -0.80 and the follower's footstep NLP is active while it
#   passes (about 9.6-21.6 s). A cylinder further in (x = -0.9, r 0.1) makes the NLP detour 0.2 m and the
#   follower falls.
# The wall is known to neither footstep planner (nobody walks towards it; its footprint is far from
# both robots' feet); the obstacles and the bar are MuJoCo collision bodies, so a bar that was not
# lifted would hit the protrusion. Changed from the paper: distances, heights, speed; the follower's
# vertical damping is lowered with its stiffness (150 -> 40 N s/m: with K_z = 10 and C_z = 150 its hands
# rise with a 15 s time constant and the bar pivots instead of rising); the follower's hands hold the
# bar's end side by side (G1 grasp), not one vertical handle.
name: s4_lift_over_obstacle
object: {kind: bar, mass: 10.0}
duration: 50.0
leader:
  kind: robot
  velocity_profile:
    - [0.0, 0.0, 0.04, 0.0]
  lift_profile: [[0.0, 0.0], [5.0, 0.0], [15.0, 0.14], [40.0, 0.14], [46.0, 0.0]]
obstacles:
  - {kind: box, x: 0.0, y: 0.125, size: [0.2, 1.45, 0.65], known_to: []}
  - {kind: box, x: 0.0, y: 1.1, size: [0.2, 0.5, 0.84], known_to: []}
  - {kind: box, x: 0.0, y: 2.075, size: [0.2, 1.45, 0.65], known_to: []}
  - {kind: cylinder, x: -1.0, y: 0.6, radius: 0.08, height: 0.04, known_to: [follower]}
follower: {stiffness: [20.0, 20.0, 10.0], damping: [50.0, 50.0, 40.0]}
seed: 0
