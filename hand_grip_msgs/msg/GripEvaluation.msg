# One evaluation of Algorithm 1 (hand placement, grip fixing, maximum support force).

uint8 STATUS_OK = 0
uint8 STATUS_NO_HANDLE_CONTACT = 1     # the hand never touched the handle
uint8 STATUS_UNSTABLE = 2              # the simulation diverged (NaN or runaway velocities)
uint8 STATUS_STAGE1_TIMEOUT = 3        # stage 1 (placement) did not settle in time
uint8 STATUS_STAGE2_TIMEOUT = 4        # stage 2 (force search) did not converge in time
uint8 STATUS_TORQUE_LIMIT = 5          # a joint torque limit was exceeded at the smallest support force
uint8 STATUS_INVALID_INPUT = 6         # the request was rejected before simulating
uint8 STATUS_CANCELED = 7              # the evaluation was canceled

builtin_interfaces/Time stamp
uint64 id

# inputs
geometry_msgs/Quaternion hand_orientation   # palm frame in the wall frame
geometry_msgs/Vector3 force_direction       # unit pull on the hand, wall frame
geometry_msgs/Point palm_position_init      # [m] wall frame
float64[] finger_angles_target              # [rad] 16, DESIGN.md joint order
bool gravity
HandleGeometry handle

# outputs
uint8 status
string status_message
float64 max_force                           # [N] F_max
geometry_msgs/Point palm_position           # [m] final palm position
float64[] finger_angles                     # [rad] 16, the fixed grip
Contact[] contacts
uint8 fingertips_in_contact
float64 objective                           # Eq. 2 value (NaN when not computed)
uint32 steps                                # ODE steps in both stages
float64 cpu_time                            # [s] CPU time of the evaluation
