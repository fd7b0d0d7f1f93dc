"""A right and a left hand in one ROS graph: two ``hand_grip`` nodes in the namespaces of
config/launch/two_hands.yaml (``/right``, ``/left``), each with its frame prefix, its wall position in
the shared z-up ``world`` and its own bag folder under ``bag_root``.

    ros2 launch hand_grip_node two_hands.launch.py [bag_root:=bags] [params_file:=...]

The namespaces and parameters come from ``hand_grip_node.ros.hands``, which the integration test
uses too, so what this file starts is what the test checks.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from hand_grip_node.ros.hands import hands
from hand_grip_node.ros.node import CONFIG_FILE, config_file


def _nodes(context):
    bag_root = LaunchConfiguration("bag_root").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    return [Node(package="hand_grip_node", executable="hand-grip-node", name="hand_grip",
                 namespace=hand.namespace, output="screen", emulate_tty=True,
                 parameters=[params_file, hand.parameters(bag_root)])
            for hand in hands()]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("bag_root", default_value="bags",
                              description="each hand records into <bag_root>/<namespace>"),
        DeclareLaunchArgument("params_file", default_value=str(config_file()),
                              description=f"node parameters ({CONFIG_FILE})"),
        OpaqueFunction(function=_nodes),
    ])
