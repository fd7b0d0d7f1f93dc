"""Message bytes exactly as a subscriber receives them (issue 12).

``rclpy.serialization.serialize_message`` calls ``rmw_serialize``; rmw_fastrtps (Jazzy) sizes its
buffer with the type support's *estimate* and returns that whole buffer, not the length the
serializer actually wrote.  The estimate pads an empty ``float64[]`` (or any empty sequence of
8-byte primitives) to 8-byte alignment as if an element followed: a JointState with empty
``velocity`` and ``effort`` came out 8 bytes too long, the tail uninitialised memory, and
strict CDR readers (rosbags: "CDR message size mismatch") refused it.  Publishing is not
affected: the publisher sends the serializer's real length.

:func:`wire_bytes` serialises with rclpy and cuts the buffer to the true CDR (XCDR1, little
endian) length, computed here from the message's field types (``SLOT_TYPES``).
"""
from __future__ import annotations

from rclpy.serialization import serialize_message
from rosidl_parser.definition import (AbstractSequence, AbstractString, AbstractWString, Array,
                                      BasicType, NamespacedType)

ENCAPSULATION = 4   # the CDR header (representation id and options) before the payload
_SIZES = {"boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
          "int32": 4, "uint32": 4, "float": 4, "wchar": 2, "int64": 8, "uint64": 8, "double": 8,
          "long double": 16}


def _align(offset: int, size: int) -> int:
    # XCDR1 aligns to the primitive's size, at most 8 (long double too)
    return offset + (-offset) % min(size, 8)


def _end(value, slot, offset: int) -> int:
    """Offset (from the payload start) just after ``value`` of type ``slot`` written at
    ``offset``."""
    if isinstance(slot, BasicType):
        size = _SIZES[slot.typename]
        return _align(offset, size) + size
    if isinstance(slot, AbstractString):
        return _align(offset, 4) + 4 + len(value.encode("utf-8")) + 1
    if isinstance(slot, AbstractWString):
        raise NotImplementedError("wstring fields are not supported")
    if isinstance(slot, NamespacedType):
        for name, sub in zip(value.__slots__, value.SLOT_TYPES):
            offset = _end(getattr(value, name), sub, offset)
        return offset
    if isinstance(slot, (Array, AbstractSequence)):
        if isinstance(slot, AbstractSequence):
            offset = _align(offset, 4) + 4   # the element count
        inner = slot.value_type
        if isinstance(inner, BasicType):
            if len(value) == 0:
                return offset                # nothing follows, so no padding either
            size = _SIZES[inner.typename]
            return _align(offset, size) + size * len(value)
        for element in value:
            offset = _end(element, inner, offset)
        return offset
    raise TypeError(f"unknown field type {slot!r}")


def cdr_length(msg) -> int:
    """Length in bytes of ``msg`` serialised as CDR, encapsulation header included."""
    offset = 0
    for name, slot in zip(msg.__slots__, msg.SLOT_TYPES):
        offset = _end(getattr(msg, name), slot, offset)
    return ENCAPSULATION + offset


def wire_bytes(msg) -> bytes:
    """``msg`` as CDR bytes, exactly as long as on the wire."""
    data = serialize_message(msg)
    length = cdr_length(msg)
    if length > len(data):
        raise ValueError(f"{type(msg).__name__}: computed CDR length {length} exceeds the "
                         f"{len(data)} bytes rmw_serialize returned")
    return bytes(data[:length])
