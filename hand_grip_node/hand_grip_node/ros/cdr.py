"""Message bytes exactly as a subscriber receives them (issue 12).

``rclpy.serialization.serialize_message`` calls ``rmw_serialize``; rmw_fastrtps (Jazzy) sizes its
buffer with the type support's *estimate* and returns that whole buffer, not the length the
serializer actually wrote.  The estimate pads an empty ``float64[]`` (or any empty sequence of
8-byte primitives) to 8-byte alignment as if an element followed: a JointState with empty
``velocity`` and ``effort`` came out 8 bytes too long, the tail uninitialised memory, and
strict CDR readers (rosbags: "CDR message size mismatch") refused it.  Publishing is not
affected: the publisher sends the serializer's real length.

:func:`wire_bytes` serialises with rclpy and cuts the buffer to the true CDR (XCDR1, little
endian) length, computed here from the message's field types (``SLOT_TYPES``); it pads the end
to 4 bytes as Fast DDS does, so a recorded message has the length and every data byte a
subscriber receives.  The alignment padding inside, which both ``rmw_serialize`` and the
publisher leave uninitialised (measured: bits of earlier strings arrive there), is zeroed so
bags are deterministic.
"""
from __future__ import annotations

from rclpy.serialization import serialize_message
from rosidl_parser.definition import (AbstractSequence, AbstractString, AbstractWString, Array,
                                      BasicType, NamespacedType)

ENCAPSULATION = 4   # the CDR header (representation id and options) before the payload
# Fast DDS sends the serialized payload zero-padded to a multiple of 4 bytes (measured: a
# 14533-byte MarkerArray arrives as 14536 bytes, options still 0); rosbag2 records those bytes.
PAYLOAD_ALIGNMENT = 4
_SIZES = {"boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
          "int32": 4, "uint32": 4, "float": 4, "wchar": 2, "int64": 8, "uint64": 8, "double": 8,
          "long double": 16}


class _Layout:
    """Walks a message in CDR order: the end offset and the alignment padding on the way."""

    def __init__(self):
        self.offset = 0          # from the payload start
        self.padding = []        # (start, end) of every alignment gap

    def align(self, size: int) -> None:
        # XCDR1 aligns to the primitive's size, at most 8 (long double too)
        gap = (-self.offset) % min(size, 8)
        if gap:
            self.padding.append((self.offset, self.offset + gap))
            self.offset += gap

    def primitive(self, size: int, count: int = 1) -> None:
        self.align(size)
        self.offset += size * count

    def field(self, value, slot) -> None:
        if isinstance(slot, BasicType):
            self.primitive(_SIZES[slot.typename])
        elif isinstance(slot, AbstractString):
            self.primitive(4)
            self.offset += len(value.encode("utf-8")) + 1
        elif isinstance(slot, AbstractWString):
            raise NotImplementedError("wstring fields are not supported")
        elif isinstance(slot, NamespacedType):
            self.message(value)
        elif isinstance(slot, (Array, AbstractSequence)):
            if isinstance(slot, AbstractSequence):
                self.primitive(4)            # the element count
            inner = slot.value_type
            if isinstance(inner, BasicType):
                if len(value):               # nothing follows an empty one, so no padding
                    self.primitive(_SIZES[inner.typename], len(value))
            else:
                for element in value:
                    self.field(element, inner)
        else:
            raise TypeError(f"unknown field type {slot!r}")

    def message(self, msg) -> None:
        for name, slot in zip(msg.__slots__, msg.SLOT_TYPES):
            self.field(getattr(msg, name), slot)


def _layout(msg) -> _Layout:
    layout = _Layout()
    layout.message(msg)
    return layout


def padding(msg) -> list:
    """(start, end) byte ranges of ``msg``'s CDR bytes that carry no data: alignment gaps and
    the tail up to 4 bytes.  Their content is unspecified (the wire carries whatever was in
    the sender's buffer there), so two serialisations of one message may differ only there."""
    layout = _layout(msg)
    gaps = [(ENCAPSULATION + a, ENCAPSULATION + b) for a, b in layout.padding]
    end = ENCAPSULATION + layout.offset
    return gaps + [(end, end + (-end % PAYLOAD_ALIGNMENT))]


def cdr_length(msg) -> int:
    """Length in bytes of ``msg`` serialised as CDR, encapsulation header included."""
    return ENCAPSULATION + _layout(msg).offset


def wire_bytes(msg) -> bytes:
    """``msg`` as CDR bytes exactly as a subscriber receives them (and rosbag2 records them):
    what the serializer wrote, alignment padding zero (rmw_serialize leaves whatever was in its
    buffer there, and so does the publisher: see :func:`padding`), then zeros up to a multiple
    of 4 bytes, as Fast DDS pads the payload."""
    data = serialize_message(msg)
    layout = _layout(msg)
    length = ENCAPSULATION + layout.offset
    if length > len(data):
        raise ValueError(f"{type(msg).__name__}: computed CDR length {length} exceeds the "
                         f"{len(data)} bytes rmw_serialize returned")
    out = bytearray(data[:length])
    for start, end in layout.padding:
        out[ENCAPSULATION + start:ENCAPSULATION + end] = bytes(end - start)
    return bytes(out) + bytes(-length % PAYLOAD_ALIGNMENT)
