# One evaluation of Algorithm 1 (hand placement, grip fixing, maximum support force).

uint8 STATUS_OK = 0
uint8 STATUS_NO_HANDLE_CONTACT = 1     # the hand never touched the handle
uint8 STATUS_UNSTABLE = 2              # the simulation diverged (NaN or runaway velocities)
uint8 STATUS_STAGE1_TIMEOUT = 3        # stage 1 (placement) did not settle in time
uint8 STATUS_STAGE2_TIMEOUT = 4        # stage 2 (force search) did not converge in time
uint8 STATUS_TORQUE_LIMIT = 5          # a joint torque limit was exceeded at the smallest support force
uint8 STATUS_INVALID_INPUT = 6         # the request was rejected before simulating
uint8 STATUS_CANCELED = 7              # the evaluation was canceled

std_msgs/Header header                      # stamp: when it was published; frame_id: the wall frame
                                            # (with the node's frame_prefix, e.g. "right/wall"), in
                                            # which every position, direction and force below is given
uint64 id

# inputs
geometry_msgs/Quaternion hand_orientation   # palm frame in the wall frame
geometry_msgs/Vector3 force_direction       # unit pull on the hand, wall frame
geometry_msgs/Point palm_position_init      # [m] wall frame
# Joint arrays: 16 angles in this order (sensor_msgs/JointState names, docs/design.md):
# index_mcp index_pip index_dip middle_mcp middle_pip middle_dip ring_mcp ring_pip ring_dip
# little_mcp little_pip little_dip thumb_cmc_flex thumb_cmc_abd thumb_mcp thumb_ip
float64[16] finger_angles_target            # [rad] target posture (all 0 when the request was refused)
bool gravity
HandleGeometry handle

# outputs
uint8 status
string status_message
float64 max_force                           # [N] F_max
geometry_msgs/Point palm_position           # [m] final palm position
float64[16] finger_angles                   # [rad] the fixed grip (all 0 when nothing was simulated)
Contact[] contacts
uint8 fingertips_in_contact
float64 objective                           # Eq. 2 value (NaN when not computed)
uint32 steps                                # ODE steps in both stages
builtin_interfaces/Duration cpu_time        # CPU time of the evaluation
Contact[] internal_contacts                 # finger-finger contacts of the fixed grip, at F_max: frozen at the end of
                                            # stage 1 and kept as constant internal loads in stage 2; force acts on
                                            # body from other (other gets -force); with contacts, the body poses and
                                            # the weights they give every joint torque

# Physics certificate at F_max (simcore/README.md "Physics certificate"), computed from outside
# the simulator. NaN when status != OK (no F_max) or when it was not computed (lookup answers from an atlas).
float64 force_residual                      # |sum of contact forces + F_max e_force + weight| / max(F_max, weight)
float64 friction_ratio_pyramid              # max over contacts of max(|f.t1|, |f.t2|) / (mu n); t1, t2 = ODE's
                                            # dPlaneSpace(normal), n = f.normal (inf: friction without a normal force)
float64 friction_ratio_cone                 # max over contacts of |f - n normal| / (mu n)
float64 torque_ratio                        # max over the 16 joint axes of |tau| / limit, tau recomputed from the
                                            # contacts, internal contacts and weights of the bodies distal of the joint
float64 joint_off_axis                      # [rad] max angle between a hinge axis carried by its parent and by its
                                            # child body (thumb CMC: its two axes' deviation from perpendicular)
float64 joint_separation                    # [m] max distance between a joint anchor carried by parent and child
float64 static_force                        # [N] F_static: the largest force the same contacts can hold (mu
                                            # pyramid, the 16 torque limits, force balance with the weight; a
                                            # linear program); inf: no joint limits it; 0: they hold no pull at all
float64 static_ratio                        # F_max / F_static
