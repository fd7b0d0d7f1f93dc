# One contact point between the hand and the handle or wall, or between two fingers (wall frame, SI units).

string body                         # hand body name, e.g. "palm", "index_3"
bool fingertip                      # true for a distal phalanx (…_3)
geometry_msgs/Point position        # [m]
geometry_msgs/Vector3 normal        # unit, pointing from the environment (or other) into the hand body
geometry_msgs/Vector3 force         # [N] force of the environment (or other) on the hand body
string other                        # what touches the hand: "handle", "wall"; in an internal (finger-finger)
                                    # contact the other hand body, which gets -force
