# Two hands in one ROS graph: what hand_grip_node/launch/two_hands.launch.py starts, and what
# test/integration/test_two_hands.py starts as two processes (hand_grip_node.ros.hands reads
# this file for both). Each hand: its namespace (every node name is private or relative, so the
# right hand serves /right/hand_grip/evaluate_grip) and the node parameters it overrides on top
# of config/hand_grip_node.yaml. Bags go to <bag root>/<namespace>.
hands:
  right:
    namespace: right
    parameters:
      hand: right
      frame_prefix: right/
      # The two handles side by side on one wall, in parent_frame [m]. Estimate: a shoulder
      # width (~0.4 m, a climber's hands on two holds at one height) between the handles.
      wall_position.x: 0.2
  left:
    namespace: left
    parameters:
      hand: left
      frame_prefix: left/
      wall_position.x: -0.2
