"""The ROS 2 side: the node ``hand_grip``, its lookup service, message conversion and the one
validation of requests, markers, TF, the MCAP recorder and the bag tools."""
