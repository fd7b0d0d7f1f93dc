"""Reading simcore results and the things that stand for them (messages, dicts, bags).

A recorded GripEvaluation, a dict from a bag and a live simcore result name the same
quantities slightly differently; these accessors take any of them. No ROS in here.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence


def attr(obj, *names, default=None):
    """First of ``names`` present on ``obj`` as an attribute or a mapping key."""
    for name in names:
        if isinstance(obj, Mapping) and name in obj:
            return obj[name]
        if not isinstance(obj, Mapping) and hasattr(obj, name):
            return getattr(obj, name)
    return default


def pose_of(pose) -> tuple:
    """((x, y, z), (qx, qy, qz, qw)) from a (position, quaternion) pair or an object/dict with
    position/orientation."""
    position = attr(pose, "position", "pos")
    if position is None:
        position, orientation = pose[0], pose[1]
    else:
        orientation = attr(pose, "orientation", "quaternion", "quat", default=(0, 0, 0, 1))
    return tuple(float(v) for v in position), tuple(float(v) for v in orientation)


def body_poses(result, body_names: Sequence[str]) -> dict:
    """{body: (position, quaternion)} of a simcore result (a dict, or a list in body order)."""
    poses = attr(result, "body_poses", default={}) or {}
    if isinstance(poses, Mapping):
        return {str(k): pose_of(v) for k, v in poses.items()}
    return {name: pose_of(p) for name, p in zip(body_names, poses)}


def static_force_of(result_like) -> float:
    """F_static of a simcore result (its certificate) or of a GripEvaluation-like object (its
    ``static_force``); NaN when there is none."""
    certificate = attr(result_like, "certificate")
    source = certificate if certificate is not None else result_like
    return float(attr(source, "static_force", default=math.nan))
