"""Bags the real node wrote, read by rosbags (issue 12): every message of every topic, goal and
service bags, deserialises; /joint_states, /tf, evaluations and markers in the bags have the
length and every data byte a subscriber received over the wire (alignment padding, whose
content CDR leaves open and the publisher fills with leftovers, aside)."""
import pytest
from rclpy.serialization import deserialize_message
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from hand_grip_msgs.action import FindMaxForce
from hand_grip_msgs.msg import GripEvaluation
from hand_grip_msgs.srv import EvaluateGrip
from hand_grip_node.ros.cdr import padding
from hand_grip_node.ros.recorder import read_bag

pytestmark = pytest.mark.integration
RAW = {"/joint_states": JointState, "/tf": TFMessage, "/hand_grip/evaluations": GripEvaluation,
       "/hand_grip/markers": MarkerArray}


def test_node_bags_deserialise_in_rosbags_byte_exact(h, ros, tmp_path):
    node = h.NodeProcess(tmp_path / "bags")
    try:
        client_node = ros.node("bag_interop_client")
        wire = {topic: [] for topic in RAW}
        for topic, kind in RAW.items():
            client_node.create_subscription(kind, topic, wire[topic].append, 1000, raw=True)
        assert h.wait_until(lambda: all(client_node.count_publishers(t) >= 1 for t in RAW), 20)
        client = client_node.create_client(EvaluateGrip, "/hand_grip/evaluate_grip")
        assert client.wait_for_service(timeout_sec=20)
        for _ in range(3):
            assert h.call(client, h.reference_service_request(), 60).success
        action = ActionClient(client_node, FindMaxForce, "/hand_grip/find_max_force")
        assert action.wait_for_server(timeout_sec=20)
        handle = h.wait_for(ros.run(action.send_goal_async,
                                    h.reference_goal(max_evaluations=60, population_size=10)), 20)
        answer = h.wait_for(ros.run(handle.get_result_async), 120)
        assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.message
        assert h.wait_until(lambda: len(wire["/hand_grip/evaluations"]) >= 63, 10)
    finally:
        assert node.stop() == 0, node.log()[-3000:]
    bags = {p.name.split("_")[0]: p for p in (tmp_path / "bags").iterdir()}
    assert set(bags) == {"goal", "service"}
    recorded = {topic: set() for topic in RAW}
    for kind, bag in bags.items():
        contents = read_bag(bag)
        assert contents.finished
        counts = h.rosbags_counts(bag)           # raises on any message rosbags cannot read
        linear = {}
        for m in contents.messages:
            linear[m.topic] = linear.get(m.topic, 0) + 1
            if m.topic in recorded:
                recorded[m.topic].add(_data_bytes(m.data, RAW[m.topic]))
        assert counts == linear, kind
        assert {"/joint_states", "/tf", "/hand_grip/evaluations", "/hand_grip/markers",
                "/robot_description"} <= set(counts), kind
        assert counts["/tf"] == counts["/joint_states"] == counts["/hand_grip/evaluations"]
    assert bags["goal"].name.endswith(answer.result.bag_path.rsplit("_", 1)[-1])
    assert len(bags["goal"].name.rsplit("_", 1)[-1]) == 32       # the whole goal UUID
    for topic, received in wire.items():
        assert received, topic
        missing = [len(b) for b in received if _data_bytes(b, RAW[topic]) not in recorded[topic]]
        assert not missing, f"{topic}: {len(missing)} received messages not byte-equal in a bag"


def _data_bytes(data: bytes, kind) -> bytes:
    """The bytes with the padding (content unspecified: the publisher sends whatever its buffer
    held there) blanked, the length kept: what must be equal between wire and bag."""
    out = bytearray(data)
    for start, end in padding(deserialize_message(bytes(data), kind)):
        assert end <= len(out), "shorter than its CDR length"
        out[start:end] = b"\xff" * (end - start)
    return bytes(out)
