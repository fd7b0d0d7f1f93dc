"""Geometry of requests: rotations, e_force, and norms that neither overflow nor underflow.

Rotations and :func:`scaled_norm` are simcore's (:mod:`simcore.rotation`, the one module of the
project's Python rotation and unit-vector maths), under the names this package uses.

Norms (issue 12):

``sqrt(sum(v * v))`` squares each component first: components beyond ~1e154 overflow to inf and
below ~1e-154 underflow to 0, so ``(1e-170, 0, 0)`` looked like the zero vector and
``(0, 1e200, 0)`` like an infinite one.  ``math.hypot`` scales before squaring; where even the
norm overflows (or is subnormal) the components are divided by the largest |component| first,
so the unit vector is right for every finite input.  No ROS in here:
the node's validation (:mod:`hand_grip_node.ros.messages`) and the atlas lookup
(:mod:`hand_grip_node.studies.atlas.spec`) both use it.
"""
from __future__ import annotations

import math
import sys
from typing import Sequence

import numpy as np
from simcore import force_direction as simcore_force_direction
from simcore.rotation import axis_matrix, principal, rpy  # noqa: F401 - re-exported
from simcore.rotation import from_matrix as matrix_quaternion
from simcore.rotation import matrix as quaternion_matrix
from simcore.rotation import scaled_norm  # noqa: F401 - re-exported


def norm_text(norm: float) -> str:
    """A norm for a message: '%.6g', and what an overflowed one means."""
    return f"{norm:.6g}" if math.isfinite(norm) else f"> {sys.float_info.max:.6g}"


def effective_force_direction(hand_orientation, force_direction) -> np.ndarray:
    """e_force as a unit vector; all-zero means -y_palm ("along the palm, pulling"). The check
    is simcore's (``simcore.force_direction``), the boundary every request crosses; the
    orientation must be a finite, non-zero quaternion (:func:`quaternion_matrix`)."""
    quaternion_matrix(hand_orientation)
    q = np.asarray(hand_orientation, dtype=float)
    return simcore_force_direction(force_direction, q / np.linalg.norm(q))
