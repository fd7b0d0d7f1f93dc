"""The node's name and every ROS name it serves, publishes or records: defined once here, used by
the node, the lookup service, the CLI, the bag tools and the tests. Plain strings: no rclpy."""

NODE_NAME = "hand_grip"
SERVICE = "/hand_grip/evaluate_grip"
ACTION = "/hand_grip/find_max_force"
LOOKUP_SERVICE = "/hand_grip/lookup_max_force"
TOPIC_EVALUATIONS = "/hand_grip/evaluations"
TOPIC_MARKERS = "/hand_grip/markers"
TOPIC_JOINT_STATES = "/joint_states"
TOPIC_ROBOT_DESCRIPTION = "/robot_description"
TOPIC_TF = "/tf"
# recorded only (the action's own feedback/result topics carry the same data live)
TOPIC_PROGRESS = "/hand_grip/find_max_force/progress"
TOPIC_OUTCOME = "/hand_grip/find_max_force/outcome"
