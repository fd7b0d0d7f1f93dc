"""A GripEvaluation served and received across two processes over Fast DDS (issue 2).

The server is a plain rclpy process (no simcore): it answers EvaluateGrip with a fully populated
GripEvaluation and publishes the same message; this process compares every field."""
import math
import os
import subprocess
import sys
import textwrap

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile

from hand_grip_node.ros.messages import to_plain

from hand_grip_msgs.msg import GripEvaluation
from hand_grip_msgs.srv import EvaluateGrip

pytestmark = pytest.mark.integration

BUILD = textwrap.dedent("""
    from builtin_interfaces.msg import Duration
    from geometry_msgs.msg import Point, Quaternion, Vector3
    from hand_grip_msgs.msg import Contact, GripEvaluation, HandleGeometry
    def build():
        e = GripEvaluation(id=42, gravity=True, status=GripEvaluation.STATUS_TORQUE_LIMIT,
                           status_message="index_pip over its torque limit", max_force=123.456,
                           fingertips_in_contact=4, objective=-98.7, steps=12345,
                           cpu_time=Duration(sec=0, nanosec=62500000))
        e.header.stamp.sec, e.header.stamp.nanosec = 1700000000, 123456789
        e.header.frame_id = "right/wall"
        e.hand_orientation = Quaternion(x=0.1, y=-0.2, z=0.3, w=0.927)
        e.force_direction = Vector3(x=0.0, y=-1.0, z=0.0)
        e.palm_position_init = Point(x=0.01, y=-0.07, z=0.04)
        e.palm_position = Point(x=0.011, y=-0.072, z=0.041)
        e.finger_angles_target = [0.05 * i for i in range(16)]
        e.finger_angles = [0.04 * i for i in range(16)]
        e.handle = HandleGeometry(preset="jug", width=0.2, height=0.03, depth=0.03, inclination=-0.35)
        e.contacts = [Contact(body=f"{f}_3", fingertip=True, position=Point(x=0.01 * k, y=0.015, z=0.03),
                              normal=Vector3(x=0.0, y=1.0, z=0.0), force=Vector3(x=0.5, y=20.0 + k, z=-3.0))
                      for k, f in enumerate(["index", "middle", "ring", "little"])]
        return e
""")

SERVER = BUILD + textwrap.dedent("""
    import rclpy
    from rclpy.node import Node
    from hand_grip_msgs.srv import EvaluateGrip
    rclpy.init()
    node = Node("msgs_server")
    from rclpy.qos import DurabilityPolicy, QoSProfile
    # transient local: a subscriber whose reader is matched a moment late still gets it
    pub = node.create_publisher(GripEvaluation, "/msgs_test/evaluation",
                                QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    def serve(request, response):
        response.success, response.message, response.evaluation = True, "ok", build()
        response.evaluation.hand_orientation = request.hand_pose_init.orientation  # echo an input
        pub.publish(build())
        return response
    node.create_service(EvaluateGrip, "/msgs_test/evaluate_grip", serve)
    print("serving", flush=True)
    from rclpy.executors import ExternalShutdownException
    try:
        rclpy.spin(node)
    except ExternalShutdownException:   # the test's SIGTERM; any other error stays visible
        pass
""")


def test_grip_evaluation_across_processes(h, ros):
    namespace = {}
    exec(BUILD, namespace)
    expected = namespace["build"]()
    server = subprocess.Popen([sys.executable, "-c", SERVER], stdout=subprocess.PIPE, text=True,
                              env=dict(os.environ))
    try:
        assert server.stdout.readline().strip() == "serving"
        node = ros.node("msgs_client")
        received = []
        node.create_subscription(GripEvaluation, "/msgs_test/evaluation", received.append,
                                 QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        client = node.create_client(EvaluateGrip, "/msgs_test/evaluate_grip")
        assert client.wait_for_service(timeout_sec=20)
        assert h.wait_until(lambda: node.count_publishers("/msgs_test/evaluation") == 1, 20)
        request = EvaluateGrip.Request()
        request.hand_pose_init.orientation.w = 1.0
        request.finger_angles_target = [math.pi / 8] * 16
        response = h.call(client, request, 20)
        assert response.success and response.message == "ok"
        expected_response = to_plain(expected)
        expected_response["hand_orientation"] = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        assert to_plain(response.evaluation) == expected_response
        assert h.wait_until(lambda: received, 20)
        assert to_plain(received[0]) == to_plain(expected)
        assert received[0].contacts[3].force.y == 23.0
    finally:
        server.terminate()
        try:
            server.wait(5)
        except subprocess.TimeoutExpired:  # rclpy's SIGTERM handler did not end spin(): kill
            server.kill()
            server.wait(5)
