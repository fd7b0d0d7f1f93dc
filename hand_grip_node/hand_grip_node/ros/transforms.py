"""TF of one evaluated grip (issue 12): ``wall`` -> ``palm`` -> every URDF link, as a
``tf2_msgs/msg/TFMessage`` for ``/tf``.

RViz's RobotModel (fixed frame ``wall``) and Foxglove pose the URDF of ``/robot_description``
from these transforms, so they show the grip the markers show.  Every transform changes with
each grip (the palm moves, every joint bends), so all go on ``/tf``; nothing is constant enough
for ``/tf_static``.  Links of bodies take their frame from the simulated body pose (the same
poses the markers draw); the massless link between the thumb CMC's two axes (:mod:`urdf`) is
placed by the first axis' simulated angle.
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

WORLD = "wall"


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


def grip_transforms(result, description, stamp_ns: int, tree=None) -> TFMessage:
    """TFMessage: ``wall`` -> root link (``palm``), then each URDF joint's parent -> child."""
    links, joints = tree or kinematic_tree(description)
    poses = link_poses(result, description, (links, joints))
    stamp = stamp_msg(stamp_ns)
    out = TFMessage()
    root = links[0].name
    if root not in poses:
        return out
    out.transforms.append(_transform(WORLD, root, poses[root], stamp))
    for joint in joints:
        if joint.parent in poses and joint.child in poses:
            out.transforms.append(_transform(joint.parent, joint.child,
                                             relative(poses[joint.parent], poses[joint.child]),
                                             stamp))
    return out
