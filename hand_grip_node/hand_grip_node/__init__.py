"""hand_grip_node: posture synergies, CMA-ES grip search, the rclpy node, MCAP recorder and CLI."""
