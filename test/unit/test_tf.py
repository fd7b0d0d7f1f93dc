"""TF of a grip (issue 12): wall -> palm -> every URDF link, consistent with the URDF, and the
vendored tf2_msgs with upstream's type hash."""

import numpy as np
import pytest
import simcore
from tf2_msgs.msg import TFMessage

from hand_grip_node.core.geometry import quaternion_matrix
from hand_grip_node.ros.recorder import type_hash
from simcore import JOINT_NAMES
from hand_grip_node.core.geometry import axis_matrix
from hand_grip_node.ros.transforms import grip_transforms
from hand_grip_node.core.urdf import kinematic_tree


@pytest.fixture(scope="module")
def grip():
    cfg = simcore.load_config()
    description = simcore.hand_description(cfg)
    return description, simcore.evaluate(simcore.reference_request(cfg), cfg)


def test_every_urdf_link_has_a_transform_from_wall(grip):
    description, result = grip
    links, joints = kinematic_tree(description)
    msg = grip_transforms(result, description, 123)
    assert isinstance(msg, TFMessage)
    children = [t.child_frame_id for t in msg.transforms]
    assert sorted(children) == sorted(link.name for link in links)   # 17 links, each once
    first = msg.transforms[0]
    assert (first.header.frame_id, first.child_frame_id) == ("wall", "palm")
    palm = result.body_poses["palm"]
    t = first.transform
    assert np.allclose([t.translation.x, t.translation.y, t.translation.z], palm[0])
    assert all(tf.header.stamp.nanosec == 123 for tf in msg.transforms)
    parents = {tf.child_frame_id: tf.header.frame_id for tf in msg.transforms}
    assert parents == {"palm": "wall", **{j.child: j.parent for j in joints}}


def test_each_joint_transform_is_its_urdf_origin_turned_by_the_joint_angle(grip):
    description, result = grip
    _, joints = kinematic_tree(description)
    angles = dict(zip(JOINT_NAMES, result.finger_angles))
    by_child = {tf.child_frame_id: tf.transform
                for tf in grip_transforms(result, description, 0).transforms}
    for joint in joints:
        t = by_child[joint.child]
        position = np.array([t.translation.x, t.translation.y, t.translation.z])
        rotation = quaternion_matrix((t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w))
        origin_pos, origin_rot = joint.origin
        # the simulated joints separate by < 1 mm and bend as the URDF says (ODE joint error)
        assert np.linalg.norm(position - origin_pos) < 1e-3, joint.name
        expected = origin_rot @ axis_matrix(joint.axis, angles[joint.name])
        assert np.linalg.norm(rotation - expected) < 0.03, joint.name


def test_no_body_poses_no_transforms(grip):
    description, _ = grip
    from types import SimpleNamespace
    empty = SimpleNamespace(body_poses={}, finger_angles=[])
    assert grip_transforms(empty, description, 0).transforms == []


def test_vendored_tf2_msgs_has_upstreams_type_hash():
    from rosbags.typesys import Stores, get_typestore
    upstream = get_typestore(Stores.ROS2_JAZZY)   # rosbags' own copy of the Jazzy definitions
    for name in ("tf2_msgs/msg/TFMessage", "tf2_msgs/msg/TF2Error"):
        assert type_hash(name) == upstream.hash_rihs01(name), name
    assert type_hash("tf2_msgs/msg/TFMessage") == \
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def test_wall_hangs_in_a_z_up_world_and_the_rviz_view_names_the_nodes_topics():
    """/tf_static: parent -> <prefix>wall, the wall's +y along the world's +z; the shipped RViz
    config shows the topics and the frame the node publishes."""
    from pathlib import Path

    import yaml

    from hand_grip_node.ros.names import (PARENT_FRAME, TOPIC_MARKERS, TOPIC_ROBOT_DESCRIPTION,
                                          resolve)
    from hand_grip_node.ros.transforms import wall_transform
    msg = wall_transform("world", (0.2, 0.0, 1.5), 7, "right/")
    (t,) = msg.transforms
    assert (t.header.frame_id, t.child_frame_id) == ("world", "right/wall")
    rot = quaternion_matrix((t.transform.rotation.x, t.transform.rotation.y,
                             t.transform.rotation.z, t.transform.rotation.w))
    np.testing.assert_allclose(rot @ [0, 1, 0], [0, 0, 1], atol=1e-15)    # wall up = world up
    np.testing.assert_allclose(rot @ [0, 0, 1], [0, -1, 0], atol=1e-15)   # out of the wall
    assert (t.transform.translation.x, t.transform.translation.z) == (0.2, 1.5)
    rviz = yaml.safe_load((Path(__file__).resolve().parents[2] / "hand_grip_node" / "rviz"
                           / "hand_grip.rviz").read_text())["Visualization Manager"]
    assert rviz["Global Options"]["Fixed Frame"] == PARENT_FRAME
    topics = {d["Class"]: d.get("Topic", d.get("Description Topic", {})).get("Value")
              for d in rviz["Displays"]}
    assert topics["rviz_default_plugins/RobotModel"] == resolve(TOPIC_ROBOT_DESCRIPTION)
    assert topics["rviz_default_plugins/MarkerArray"] == resolve(TOPIC_MARKERS)


def test_the_foxglove_layout_shows_the_nodes_topics_in_the_world_frame():
    import json
    from pathlib import Path

    from hand_grip_node.ros.names import (PARENT_FRAME, TOPIC_EVALUATIONS, TOPIC_MARKERS,
                                          TOPIC_OUTCOME, TOPIC_ROBOT_DESCRIPTION, resolve)
    layout = json.loads((Path(__file__).resolve().parents[2] / "config" / "foxglove"
                         / "hand_grip.json").read_text())
    panels = layout["configById"]
    three_d = panels["3D!hand"]
    assert three_d["followTf"] == PARENT_FRAME
    assert {resolve(TOPIC_ROBOT_DESCRIPTION), resolve(TOPIC_MARKERS), "/tf",
            "/tf_static"} <= set(three_d["topics"])
    plotted = {p["value"].split(".")[0] for p in panels["Plot!force"]["paths"]}
    assert plotted == {resolve(TOPIC_EVALUATIONS), resolve(TOPIC_OUTCOME)}
    assert panels["RawMessages!outcome"]["topicPath"] == resolve(TOPIC_OUTCOME)
    shown = json.dumps(layout["layout"])
    assert all(panel in shown for panel in panels)
