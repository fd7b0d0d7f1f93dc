"""TF of one evaluated grip: ``wall`` -> ``palm`` -> every URDF link, as a
``tf2_msgs/msg/TFMessage`` for ``/tf``; and the constant ``world`` -> ``wall`` for ``/tf_static``.

RViz's RobotModel and Foxglove pose the URDF of ``robot_description`` from these transforms, so
they show the grip the markers show.  Every grip transform changes with each grip (the palm
moves, every joint bends), so those go on ``/tf``; only the wall's place in the z-up world
(REP 103: the wall frame has +y up, docs/design.md) is constant and goes on ``/tf_static``.
Links of bodies take their frame from the simulated body pose (the same poses the markers draw);
the massless link between the thumb CMC's two axes (:mod:`urdf`) is placed by the first axis'
simulated angle.  Every frame but the parent (world) frame carries the node's ``frame_prefix``
(``right/palm``), as robot_state_publisher's ``frame_prefix`` does, so two hands never share one.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from tf2_msgs.msg import TFMessage

from simcore import JOINT_NAMES

from ..core.geometry import axis_matrix, matrix_quaternion, quaternion_matrix
from ..core.results import body_poses
from ..core.urdf import kinematic_tree
from .messages import stamp_msg
from .names import WALL_FRAME

# The wall frame's axes in the z-up world frame (columns x, y, z): the wall stands upright with
# its +y along the world's +z (up) and its +z (out of the wall, towards the climber) along the
# world's -y; +x stays +x. A rotation of +90 degrees about x.
WALL_AXES_IN_WORLD = np.array([[1.0, 0.0, 0.0],
                               [0.0, 0.0, -1.0],
                               [0.0, 1.0, 0.0]])


def link_poses(result, description, tree=None) -> dict:
    """{link: (position, rotation matrix)} in the wall frame of a simcore result, for every
    URDF link; {} when the result has no body poses (an evaluation that never ran)."""
    links, joints = tree or kinematic_tree(description)
    bodies = body_poses(result, [link.name for link in links if link.body is not None])
    if not bodies:
        return {}
    angles = dict(zip(JOINT_NAMES, [float(a) for a in getattr(result, "finger_angles", ())]))
    poses = {}
    for link in links:
        if link.body is None or link.name not in bodies:
            continue
        position, quaternion = bodies[link.name]
        rot = quaternion_matrix(quaternion)
        offset, body_rot = link.body_in_link            # body in its link frame
        link_rot = rot @ body_rot.T
        poses[link.name] = (np.asarray(position) - link_rot @ offset, link_rot)
    for joint in joints:                                 # massless links: parent, origin, angle
        if joint.child not in poses and joint.parent in poses:
            parent_pos, parent_rot = poses[joint.parent]
            origin_pos, origin_rot = joint.origin
            rot = parent_rot @ origin_rot @ axis_matrix(joint.axis, angles.get(joint.name, 0.0))
            poses[joint.child] = (parent_pos + parent_rot @ origin_pos, rot)
    return poses


def _transform(parent: str, child: str, pose, stamp) -> TransformStamped:
    """``child`` posed in ``parent``: ``pose`` = (position, rotation matrix)."""
    (x, y, z), rot = pose
    qx, qy, qz, qw = matrix_quaternion(rot)
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform = Transform(translation=Vector3(x=float(x), y=float(y), z=float(z)),
                              rotation=Quaternion(x=qx, y=qy, z=qz, w=qw))
    return msg


def relative(parent_pose, child_pose) -> tuple:
    """Pose of ``child`` in ``parent`` (both in one frame)."""
    (pp, pr), (cp, cr) = parent_pose, child_pose
    return pr.T @ (np.asarray(cp) - np.asarray(pp)), pr.T @ cr


def wall_transform(parent_frame: str, wall_position, stamp_ns: int,
                   frame_prefix: str = "") -> TFMessage:
    """TFMessage for ``/tf_static``: ``parent_frame`` (z-up) -> ``<frame_prefix>wall``, the wall's
    origin at ``wall_position`` [m] of the parent frame, its axes :data:`WALL_AXES_IN_WORLD`."""
    out = TFMessage()
    out.transforms.append(_transform(parent_frame, frame_prefix + WALL_FRAME,
                                     (tuple(float(v) for v in wall_position), WALL_AXES_IN_WORLD),
                                     stamp_msg(stamp_ns)))
    return out


def grip_transforms(result, description, stamp_ns: int, tree=None,
                    frame_prefix: str = "") -> TFMessage:
    """TFMessage: ``wall`` -> root link (``palm``), then each URDF joint's parent -> child, every
    frame named ``<frame_prefix><frame>``."""
    links, joints = tree or kinematic_tree(description)
    poses = link_poses(result, description, (links, joints))
    stamp = stamp_msg(stamp_ns)
    out = TFMessage()
    root = links[0].name
    if root not in poses:
        return out
    out.transforms.append(_transform(frame_prefix + WALL_FRAME, frame_prefix + root, poses[root],
                                     stamp))
    for joint in joints:
        if joint.parent in poses and joint.child in poses:
            out.transforms.append(_transform(frame_prefix + joint.parent, frame_prefix + joint.child,
                                             relative(poses[joint.parent], poses[joint.child]),
                                             stamp))
    return out
