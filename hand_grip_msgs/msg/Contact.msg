# One contact point between the hand and the handle or wall (wall frame, SI units).

string body                         # hand body name, e.g. "palm", "index_3"
bool fingertip                      # true for a distal phalanx (…_3)
geometry_msgs/Point position        # [m]
geometry_msgs/Vector3 normal        # unit, pointing from the environment into the hand
geometry_msgs/Vector3 force         # [N] force of the environment on the hand
