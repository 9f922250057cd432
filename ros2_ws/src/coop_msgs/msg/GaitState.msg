# Internal state of one agent's gait controller, published every control tick for
# recording, plots and diagnostics. Positions in the world frame unless noted.
uint8 SUPPORT_LEFT=0
uint8 SUPPORT_RIGHT=1
uint8 SUPPORT_DOUBLE=2

uint8 STATUS_OK=0          # every solver succeeded
uint8 STATUS_FALLBACK=1    # a solver failed; the shifted previous solution was used
uint8 STATUS_HOLD=2        # stepping stopped (stale input or repeated failures); balancing in place
uint8 STATUS_LET_GO=3      # the hands let go of the object after an abnormal pull; standing in place

std_msgs/Header header
geometry_msgs/Point com                    # m
geometry_msgs/Vector3 com_velocity         # m/s
geometry_msgs/Point zmp                    # m, the planned ZMP (the IS-MPC's ZMP reference this tick)
geometry_msgs/Point dcm                    # m, divergent component of motion
geometry_msgs/Vector3 disturbance_estimate # m/s^2, w_hat planned against (x, y): the observer's estimate with
                                           # mpc_state 'observer', the feed-forward of the nominal load otherwise
geometry_msgs/Vector3 com_acceleration_command  # m/s^2, the CoM acceleration given to the whole-body QP
string mpc_state                           # what IS-MPC starts from each tick (AgentParams.mpc_state)
geometry_msgs/Vector3 delta_p              # m, nominal footstep displacement (x, y) in frame F
float64 delta_theta                        # rad, nominal footstep rotation
geometry_msgs/Vector3 average_hand_error   # m, e_h in frame F
uint8 support_foot                         # SUPPORT_*
uint8 status                               # STATUS_*
float64 mpc_solve_ms                       # ms, IS-MPC solve time this tick
float64 footstep_solve_ms                  # ms, footstep planner time this tick (0 if not run)
float64 wbc_solve_ms                       # ms, whole-body QP solve time this tick
float64 tick_ms                            # ms, whole control tick
uint32 rejected_inputs                     # count of sensor messages rejected so far
uint32 solver_failures                     # count of solver failures so far
