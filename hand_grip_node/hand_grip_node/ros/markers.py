"""MarkerArray of one evaluated grip, in frame ``wall``.

Order: a DELETEALL (so the previous grip disappears), the wall patch, the handle, a text label
above the handle (F_max beside F_static, the certificate's static force; or the failure), the palm
box, each phalanx capsule (a cylinder and two spheres) in its final pose, then per contact a
sphere (fingertip contacts larger and red) and an arrow of the contact force scaled by its
magnitude.
Body markers carry the body name in ``text`` (RViz ignores it for shapes), so a recorded
MarkerArray gives back the final body poses (:func:`poses_from_markers`, used by the report).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..core.geometry import quaternion_matrix
from ..core.results import attr, body_poses, static_force_of
from ..core.text import force_label
from ..core.urdf import body_shape
from .messages import stamp_msg
from .names import WALL_FRAME

WALL = ColorRGBA(r=0.55, g=0.55, b=0.58, a=1.0)
HANDLE = ColorRGBA(r=0.80, g=0.45, b=0.15, a=1.0)
PALM = ColorRGBA(r=0.85, g=0.66, b=0.52, a=0.9)
SKIN = ColorRGBA(r=0.93, g=0.76, b=0.62, a=0.9)
CONTACT = ColorRGBA(r=1.0, g=0.65, b=0.0, a=1.0)
FINGERTIP = ColorRGBA(r=0.9, g=0.05, b=0.05, a=1.0)
LABEL = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)


@dataclass(frozen=True)
class MarkerSettings:
    """How a grip is drawn. No value of its own: each field is the node parameter
    ``markers.<field>`` of config/hand_grip_node.yaml (sources there), so a deleted or misspelt
    key is the ValueError of the node's parameter loading, naming it."""

    force_scale: float              # m per N
    wall_size: float                # m
    wall_thickness: float           # m
    contact_diameter: float         # m
    fingertip_contact_scale: float  # x contact_diameter
    text_height: float              # m, RViz TEXT_VIEW_FACING scale.z
    arrow_shaft_diameter: float     # m, RViz ARROW scale.x
    arrow_head_diameter: float      # m, RViz ARROW scale.y
    arrow_head_length: float        # m, RViz ARROW scale.z

    @classmethod
    def from_parameters(cls, value: Callable[[str], Any]) -> "MarkerSettings":
        """``value(parameter name)`` for every field (:data:`MARKER_PARAMETERS`)."""
        return cls(**{f.name: float(value(name)) for f, name in zip(fields(cls), MARKER_PARAMETERS)})


#: The node parameter of each MarkerSettings field, in field order.
MARKER_PARAMETERS = tuple(f"markers.{f.name}" for f in fields(MarkerSettings))


def _pose(position, quaternion=(0.0, 0.0, 0.0, 1.0)) -> Pose:
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in quaternion)
    return Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


class _Builder:
    def __init__(self, stamp_ns: int, frame: str):
        self.stamp = stamp_msg(stamp_ns)
        self.frame = frame
        self.markers = []

    def add(self, ns: str, kind: int, pose: Pose, scale, colour: ColorRGBA, points=()) -> Marker:
        m = Marker()
        m.header.frame_id = self.frame
        m.header.stamp = self.stamp
        m.ns = ns
        m.id = sum(1 for other in self.markers if other.ns == ns)
        m.type = kind
        m.action = Marker.ADD
        m.pose = pose
        m.scale = Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2]))
        m.color = colour
        m.lifetime = Duration()
        m.points = list(points)
        self.markers.append(m)
        return m


def grip_markers(result, description, handle: dict, stamp_ns: int,
                 settings: MarkerSettings, frame_prefix: str = "") -> MarkerArray:
    """Markers of a simcore result in frame ``<frame_prefix>wall``.  ``handle``: {width, height,
    depth, inclination} [m, rad]."""
    out = _Builder(stamp_ns, frame_prefix + WALL_FRAME)
    clear = Marker()
    clear.header.frame_id = out.frame
    clear.header.stamp = out.stamp
    clear.action = Marker.DELETEALL
    array = MarkerArray(markers=[clear])

    s, t = settings.wall_size, settings.wall_thickness
    out.add("wall", Marker.CUBE, _pose((0.0, 0.0, -0.5 * t)), (s, s, t), WALL)
    a = float(handle.get("inclination", 0.0))
    depth = float(handle["depth"])
    centre = (0.0, -0.5 * depth * math.sin(a), 0.5 * depth * math.cos(a))  # R_x(a) (0, 0, d/2)
    out.add("handle", Marker.CUBE, _pose(centre, (math.sin(a / 2), 0.0, 0.0, math.cos(a / 2))),
            (handle["width"], handle["height"], depth), HANDLE)
    ok = int(attr(result, "status", default=0)) == 0
    label = (force_label(float(attr(result, "max_force", default=0.0)), static_force_of(result)) if ok
             else str(attr(result, "status_name", default="failed")))
    above = (0.0, 0.5 * float(handle["height"]) + 2 * settings.text_height, depth)
    out.add("label", Marker.TEXT_VIEW_FACING, _pose(above), (0.0, 0.0, settings.text_height),
            LABEL if ok else FINGERTIP).text = label

    bodies = list(attr(description, "bodies"))
    names = [str(attr(b, "name")) for b in bodies]
    poses = body_poses(result, names)
    for body, name in zip(bodies, names):
        if name not in poses:
            continue
        position, quaternion = poses[name]
        shape, dims = body_shape(body)
        if shape == "box":
            out.add("palm" if name == names[0] else "bodies", Marker.CUBE,
                    _pose(position, quaternion), dims, PALM).text = name
            continue
        r, h = dims
        out.add("phalanxes", Marker.CYLINDER, _pose(position, quaternion), (2 * r, 2 * r, h),
                SKIN).text = name
        axis = quaternion_matrix(quaternion)[:, 2]
        for sign in (-1.0, 1.0):
            end = np.asarray(position) + sign * 0.5 * h * axis
            out.add("phalanx_ends", Marker.SPHERE, _pose(end), (2 * r, 2 * r, 2 * r), SKIN)

    for c in attr(result, "contacts", default=[]) or []:
        p = np.asarray([float(v) for v in attr(c, "position")])
        f = np.asarray([float(v) for v in attr(c, "force")])
        tip = bool(attr(c, "fingertip", default=False))
        d = settings.contact_diameter * (settings.fingertip_contact_scale if tip else 1.0)
        colour = FINGERTIP if tip else CONTACT
        out.add("fingertip_contacts" if tip else "contacts", Marker.SPHERE, _pose(p), (d, d, d), colour)
        magnitude = float(np.linalg.norm(f))
        if magnitude > 0:
            tail = p + f * settings.force_scale
            out.add("contact_forces", Marker.ARROW, _pose((0, 0, 0)),
                    (settings.arrow_shaft_diameter, settings.arrow_head_diameter,
                     settings.arrow_head_length), colour,
                    points=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                            Point(x=float(tail[0]), y=float(tail[1]), z=float(tail[2]))])
    array.markers.extend(out.markers)
    return array


def poses_from_markers(array: MarkerArray) -> dict:
    """{body: (position, quaternion)} of the body markers of a grip_markers() array."""
    out = {}
    for marker in array.markers:
        if marker.ns in ("palm", "bodies", "phalanxes") and marker.text:
            p, q = marker.pose.position, marker.pose.orientation
            out[marker.text] = ((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
    return out
