"""Every hand_grip_msgs type round-trips through rclpy.serialization (issue 2).

The types are discovered from the generated modules, so a type added later is covered too; every
field is filled with a non-default value (nested messages and sequences included) first."""
import inspect
import math

import pytest

from hand_grip_node.ros.messages import to_plain
from rclpy.serialization import deserialize_message, serialize_message

import hand_grip_msgs.action
import hand_grip_msgs.msg
import hand_grip_msgs.srv
from rosidl_parser.definition import (AbstractNestedType, AbstractString, BasicType,
                                      NamespacedType)


def _message_types():
    found = {}
    for module in (hand_grip_msgs.msg, hand_grip_msgs.srv, hand_grip_msgs.action):
        for name, cls in inspect.getmembers(module, inspect.isclass):
            if hasattr(cls, "get_fields_and_field_types"):
                found[f"{module.__name__}.{name}"] = cls
            for part in ("Request", "Response", "Goal", "Result", "Feedback", "Event",
                         "FeedbackMessage"):
                inner = getattr(cls, part, None)
                if inner is not None and hasattr(inner, "get_fields_and_field_types"):
                    found[f"{module.__name__}.{name}.{part}"] = inner
            for part in ("SendGoal", "GetResult"):
                service = getattr(cls, f"Impl", None)
                service = getattr(service, f"{part}Service", None) if service else None
                for side in ("Request", "Response"):
                    inner = getattr(service, side, None) if service else None
                    if inner is not None:
                        found[f"{module.__name__}.{name}.Impl.{part}.{side}"] = inner
    return found


TYPES = _message_types()


def _resolve(slot):
    """The class of a nested type; action parts are named like FindMaxForce_SendGoal_Request."""
    module = __import__(".".join(slot.namespaces), fromlist=[slot.name])
    if hasattr(module, slot.name):
        return getattr(module, slot.name)
    base, *parts = slot.name.split("_")
    cls = getattr(module, base)
    if len(parts) == 1:
        return getattr(cls, parts[0])
    return getattr(getattr(cls.Impl, f"{parts[0]}Service"), parts[1])


def _value(slot, depth: int):
    if isinstance(slot, AbstractNestedType):
        n = getattr(slot, "size", None) or min(2, getattr(slot, "maximum_size", None) or 2)
        return [_value(slot.value_type, depth) for _ in range(n)]
    if isinstance(slot, AbstractString):
        return "grip é"[:getattr(slot, "maximum_size", None) or 6]
    if isinstance(slot, NamespacedType):
        return _filled(_resolve(slot)(), depth + 1)
    if isinstance(slot, BasicType):
        t = slot.typename
        if t == "boolean":
            return True
        if t in ("float", "double"):
            return 1.25
        if t in ("octet", "uint8", "char"):
            return 7 if t != "octet" else b"\x07"
        return 3
    raise TypeError(slot)


def _filled(msg, depth: int = 0):
    if depth > 6:
        return msg
    for (name, _), slot in zip(msg.get_fields_and_field_types().items(), msg.SLOT_TYPES):
        setattr(msg, name, _value(slot, depth))
    return msg


def test_all_interfaces_found():
    names = set(TYPES)
    for expected in ("msg.GripEvaluation", "msg.Contact", "msg.HandleGeometry", "msg.SearchProgress",
                     "msg.SearchOutcome", "srv.EvaluateGrip.Request", "srv.EvaluateGrip.Response",
                     "action.FindMaxForce.Goal", "action.FindMaxForce.Result",
                     "action.FindMaxForce.Feedback"):
        assert f"hand_grip_msgs.{expected}" in names


@pytest.mark.parametrize("name", sorted(TYPES))
def test_round_trip(name):
    cls = TYPES[name]
    msg = _filled(cls())
    data = serialize_message(msg)
    back = deserialize_message(data, cls)
    assert to_plain(back) == to_plain(msg)
    assert back == msg


def test_grip_evaluation_nan_and_constants_survive():
    from hand_grip_msgs.msg import GripEvaluation
    msg = GripEvaluation(objective=math.nan, status=GripEvaluation.STATUS_CANCELED)
    back = deserialize_message(serialize_message(msg), GripEvaluation)
    assert math.isnan(back.objective) and back.status == 7


def test_poses_are_geometry_msgs_types():
    """Interface 0.3.0: EvaluateGrip's start is one geometry_msgs/Pose (theta_hand, r_hand^init);
    a goal and a lookup carry the orientation alone (the position is what a search finds)."""
    from hand_grip_msgs.action import FindMaxForce
    from hand_grip_msgs.srv import EvaluateGrip, LookupMaxForce
    fields = EvaluateGrip.Request.get_fields_and_field_types()
    assert fields["hand_pose_init"] == "geometry_msgs/Pose"
    assert not {"hand_orientation", "palm_position_init"} & set(fields)
    for request in (FindMaxForce.Goal, LookupMaxForce.Request):
        fields = request.get_fields_and_field_types()
        assert fields["hand_orientation"] == "geometry_msgs/Quaternion"
        assert "hand_pose_init" not in fields and "palm_position_init" not in fields
