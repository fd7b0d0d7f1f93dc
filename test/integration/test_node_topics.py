"""The node's publishers seen by subscribers in this process: markers, joint states,
evaluations, TF (issue 12) and the late-joining transient-local /robot_description (issue 5)."""
import time
import xml.dom.minidom

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from hand_grip_msgs.msg import GripEvaluation
from hand_grip_msgs.srv import EvaluateGrip
from simcore import JOINT_NAMES

pytestmark = pytest.mark.integration


def test_published_grip_topics(h, ros, node):
    sub = ros.node("topic_listener")
    got = {"markers": [], "joints": [], "evaluations": [], "tf": []}
    sub.create_subscription(TFMessage, "/tf", got["tf"].append, 100)
    sub.create_subscription(MarkerArray, "/hand_grip/markers", got["markers"].append, 10)
    sub.create_subscription(JointState, "/joint_states", got["joints"].append, 10)
    sub.create_subscription(GripEvaluation, "/hand_grip/evaluations", got["evaluations"].append, 10)
    client = sub.create_client(EvaluateGrip, "/hand_grip/evaluate_grip")
    assert client.wait_for_service(timeout_sec=20)
    # wait until the node's publishers have matched our subscriptions
    assert h.wait_until(lambda: all(sub.count_publishers(t) >= 1 for t in (
        "/hand_grip/markers", "/joint_states", "/hand_grip/evaluations", "/tf")), 20)

    def evaluate():
        response = h.call(client, h.reference_service_request(), 60)
        assert response.success, response.message
        return response
    response = h.send_until_arrived(evaluate, lambda: all(got.values()))
    assert all(got.values()), {k: len(v) for k, v in got.items()}
    assert h.wait_until(lambda: got["evaluations"][-1].id == response.evaluation.id, 5)
    stamp = response.evaluation.header.stamp
    assert response.evaluation.header.frame_id == "wall"
    assert h.wait_until(lambda: got["joints"][-1].header.stamp == stamp
                        and got["markers"][-1].markers[0].header.stamp == stamp
                        and got["tf"][-1].transforms[0].header.stamp == stamp, 5)

    # TF: wall -> palm -> every URDF link of this grip (RViz RobotModel, fixed frame wall)
    tf = got["tf"][-1].transforms
    assert (tf[0].header.frame_id, tf[0].child_frame_id) == ("wall", "palm")
    palm = [m for m in got["markers"][-1].markers if m.ns == "palm"][0].pose.position
    assert tf[0].transform.translation.x == pytest.approx(palm.x)
    assert tf[0].transform.translation.y == pytest.approx(palm.y)
    assert len(tf) == 17 and len({t.child_frame_id for t in tf}) == 17

    markers = got["markers"][-1].markers
    assert markers[0].action == Marker.DELETEALL
    assert all(m.header.frame_id == "wall" for m in markers)
    namespaces = {m.ns for m in markers[1:]}
    assert {"wall", "handle", "palm", "phalanxes", "contact_forces", "fingertip_contacts"} <= namespaces
    assert sum(1 for m in markers if m.ns == "phalanxes") == 15
    label = [m for m in markers if m.ns == "label"]
    assert len(label) == 1 and label[0].type == Marker.TEXT_VIEW_FACING
    assert label[0].text.startswith("F_max") and "F_static" in label[0].text
    arrows = [m for m in markers if m.ns == "contact_forces"]
    assert arrows and all(a.type == Marker.ARROW and len(a.points) == 2 for a in arrows)
    tips = [m for m in markers if m.ns == "fingertip_contacts"]
    others = [m for m in markers if m.ns == "contacts"]
    if others:  # fingertip contacts are highlighted: larger and red
        assert tips[0].scale.x > others[0].scale.x and tips[0].color.r > 0.8

    joints = got["joints"][-1]
    assert tuple(joints.name) == JOINT_NAMES
    assert list(joints.position) == pytest.approx(list(response.evaluation.finger_angles))
    assert got["evaluations"][-1].id == response.evaluation.id


def test_late_joining_robot_description(h, ros, node):
    time.sleep(0.5)  # join well after the node published its URDF
    sub = ros.node("late_description_listener")
    got = []
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=ReliabilityPolicy.RELIABLE)
    sub.create_subscription(String, "/robot_description", got.append, latched)
    assert h.wait_until(lambda: got, 20)
    urdf = xml.dom.minidom.parseString(got[0].data)
    joints = {j.getAttribute("name") for j in urdf.getElementsByTagName("joint")}
    assert set(JOINT_NAMES) <= joints
    links = {link.getAttribute("name") for link in urdf.getElementsByTagName("link")}
    assert "palm" in links and len(links) == 17     # every link gets a /tf transform
