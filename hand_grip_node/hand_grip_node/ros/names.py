"""The node's name and every ROS name it serves, publishes or records: defined once here, used by
the node, the lookup service, the CLI, the bag tools and the tests. Plain strings: no rclpy.

Every name is private (``~/...``, under the node's name) or relative (``joint_states``), so a
node started in a namespace (``--ros-args -r __ns:=/right``) serves ``/right/hand_grip/...`` and
publishes ``/right/joint_states``; two hands in one graph never share a name. Only tf2's two
topics stay absolute: every tf2 listener reads ``/tf`` and ``/tf_static``, and the hands keep
their frames apart with ``frame_prefix`` (as robot_state_publisher does).
"""

NODE_NAME = "hand_grip"
SERVICE = "~/evaluate_grip"
ACTION = "~/find_max_force"
LOOKUP_SERVICE = "~/lookup_max_force"
TOPIC_EVALUATIONS = "~/evaluations"
TOPIC_MARKERS = "~/markers"
TOPIC_JOINT_STATES = "joint_states"
TOPIC_ROBOT_DESCRIPTION = "robot_description"
TOPIC_TF = "/tf"
TOPIC_TF_STATIC = "/tf_static"
# recorded only (the action's own feedback/result topics carry the same data live)
TOPIC_PROGRESS = "~/find_max_force/progress"
TOPIC_OUTCOME = "~/find_max_force/outcome"

# frames (docs/design.md "Frames"): the wall frame (+y up) and the z-up frame it hangs in (REP 103)
WALL_FRAME = "wall"
PARENT_FRAME = "world"


def resolve(name: str, namespace: str = "/", node_name: str = NODE_NAME) -> str:
    """The fully qualified form of one of the names above for a node ``node_name`` in
    ``namespace``, as rcl expands it (``~`` = the node's own name); no remapping."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    if name.startswith("/"):
        return name
    if name.startswith("~"):
        return f"{ns}/{node_name}{name[1:]}"
    return f"{ns}/{name}"


# recorded types, by which the bag tools find a topic in any namespace
TYPE_EVALUATION = "hand_grip_msgs/msg/GripEvaluation"
TYPE_OUTCOME = "hand_grip_msgs/msg/SearchOutcome"
TYPE_MARKERS = "visualization_msgs/msg/MarkerArray"
