# One planned foot placement, in the world frame.
uint8 LEFT=0
uint8 RIGHT=1

float64 x          # m, sole centre
float64 y          # m, sole centre
float64 theta      # rad, yaw of the foot
uint8 foot         # LEFT or RIGHT
float64 t_start    # s (sim time), when this foot becomes the support foot
float64 duration   # s, length of its support phase (double + single support)
