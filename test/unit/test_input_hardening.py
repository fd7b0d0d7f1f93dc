"""Issue 12: extreme finite vectors, request strings in logs and replies, exact CDR bytes."""
import math

import pytest
from simcore import QUATERNION_TOLERANCE
from geometry_msgs.msg import Quaternion, Vector3
from rclpy.serialization import deserialize_message, serialize_message

from hand_grip_msgs.msg import GripEvaluation, HandleGeometry
from hand_grip_node.ros import messages as m
from hand_grip_node.ros.node import load_defaults
from hand_grip_node.studies.atlas.spec import pose_coordinates
from hand_grip_node.ros.cdr import cdr_length, wire_bytes
from hand_grip_node.core.text import ECHO_LIMIT, echo, printable
from hand_grip_node.core.geometry import scaled_norm
from hand_grip_node.core.handles import handle_presets

LIMITS = m.Limits.from_parameters(load_defaults().__getitem__, 7)


@pytest.mark.parametrize("components", [(1e-300, 0, 0), (1e-170, 0, 0), (1e-300, 1e-300, 1e-300),
                                        (0, -5e-324, 0), (1e-10, 0, 0)])
def test_tiny_force_direction_is_too_short(components):
    with pytest.raises(m.InvalidInput) as err:
        m.force_direction(Vector3(x=float(components[0]), y=float(components[1]),
                                  z=float(components[2])), LIMITS)
    assert str(err.value).startswith("force_direction: ") and "too short" in str(err.value)


@pytest.mark.parametrize("scale", [1.0, 1e200, 1e308, 1e-8])
def test_long_force_direction_is_normalised(scale):
    up = m.force_direction(Vector3(x=0.0, y=scale, z=0.0), LIMITS)
    assert up == (0.0, 1.0, 0.0)
    diagonal = m.force_direction(Vector3(x=scale, y=-scale, z=scale), LIMITS)
    assert diagonal == pytest.approx((3 ** -0.5, -(3 ** -0.5), 3 ** -0.5), rel=1e-15)


def test_zero_force_direction_is_the_default():
    assert m.force_direction(Vector3(), LIMITS) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("scale", [1e-300, 1e-170, 1e200, 1e308, 0.6])
def test_quaternion_far_from_unit_is_refused_with_its_norm(scale):
    with pytest.raises(m.InvalidInput) as err:
        m.quaternion(Quaternion(x=scale, y=scale, z=scale, w=scale), LIMITS)
    text = str(err.value)
    assert text.startswith("hand_orientation: has norm ") and "unit quaternion" in text
    assert "nan" not in text and (scale != 1e308 or "> 1.79769e+308" in text)


def test_quaternion_near_unit_is_normalised():
    q = m.quaternion(Quaternion(x=0.0, y=1.0 + 0.5 * QUATERNION_TOLERANCE, z=0.0, w=0.0), LIMITS)
    assert q == (0.0, 1.0, 0.0, 0.0)
    with pytest.raises(m.InvalidInput, match="^hand_orientation: is the zero quaternion"):
        m.quaternion(Quaternion(x=0.0, y=0.0, z=0.0, w=0.0), LIMITS)


def test_scaled_norm_extremes():
    assert scaled_norm([3e200, 4e200])[0] == pytest.approx(5e200)
    assert scaled_norm([3e-200, 4e-200])[0] == pytest.approx(5e-200)
    norm, unit = scaled_norm([1.5e308, 1.5e308])
    assert norm == math.inf and unit == pytest.approx((2 ** -0.5,) * 2)


def test_atlas_pose_coordinates_scale_too():
    huge = pose_coordinates((0.0, 0.0, 0.0, 1e200), (0.0, 1e200, 0.0))
    unit = pose_coordinates((0.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0))
    assert huge == unit and huge["direction"] == "up"
    for tiny in ((1e-300, 1e-300, 1e-300), (1e-170, 0.0, 0.0)):
        with pytest.raises(ValueError, match="^force_direction: has norm .* too short"):
            pose_coordinates((0.0, 0.0, 0.0, 1.0), tiny)
    with pytest.raises(ValueError, match="^hand_orientation: "):
        pose_coordinates((1e-170, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def test_echo_escapes_and_truncates():
    forged = "jug\n[ERROR] [1.0] [hand_grip]: forged\x1b[31m"
    shown = echo(forged)
    assert "\n" not in shown and "\x1b" not in shown
    assert "\\n" in shown and "\\x1b" in shown
    long = echo("x" * 100_000)
    assert len(long) < ECHO_LIMIT + 40 and "(100000 characters)" in long
    assert printable("a\nb\u2028c") == "a\\nb\\u2028c"


def test_unknown_preset_is_echoed_safely():
    presets, default = handle_presets()
    with pytest.raises(m.InvalidInput) as err:
        m.handle(HandleGeometry(preset="jug\n[ERROR] x" + "y" * 1000), presets, default, LIMITS)
    text = str(err.value)
    assert text.startswith("handle.preset: unknown preset ") and "\n" not in text
    assert len(text) < 300


def test_wire_bytes_have_the_true_cdr_length():
    joints = m.joint_state([0.1] * 16, 1_000_000_123)
    assert len(serialize_message(joints)) == cdr_length(joints) + 8  # rmw_serialize's 8 extra
    data = wire_bytes(joints)
    assert len(data) == cdr_length(joints) + (-cdr_length(joints) % 4)   # Fast DDS pads to 4
    assert deserialize_message(data, type(joints)) == joints
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    decoded = store.deserialize_cdr(data, "sensor_msgs/msg/JointState")
    assert list(decoded.position) == [0.1] * 16 and len(decoded.velocity) == 0
    assert data[21:24] == bytes(3)    # padding after the empty frame_id: zero, as on the wire
    empty = GripEvaluation()
    assert deserialize_message(wire_bytes(empty), GripEvaluation) == empty


def test_lookup_refuses_a_hostile_preset_naming_the_field():
    from hand_grip_msgs.srv import LookupMaxForce
    from hand_grip_node.ros.lookup_service import LookupHandler
    request = LookupMaxForce.Request(handle_preset="jug\n[ERROR] forged\x1b[31m" + "x" * 5000)
    response = LookupHandler(None, "no atlas")(request, LookupMaxForce.Response())
    assert not response.success and response.message.startswith("handle_preset: 'jug\\n")
    assert response.message.isprintable() and len(response.message) < 200
