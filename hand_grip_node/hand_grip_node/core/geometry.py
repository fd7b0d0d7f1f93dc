"""Geometry of requests: rotations, e_force, and norms that neither overflow nor underflow.

Rotations are simcore's (:mod:`simcore.rotation`, the one module of the project's Python
rotation maths), under the names this package uses.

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
from simcore.rotation import axis_matrix, principal, rpy  # noqa: F401 - re-exported
from simcore.rotation import from_matrix as matrix_quaternion
from simcore.rotation import matrix as quaternion_matrix


def scaled_norm(values: Sequence[float]) -> tuple[float, tuple]:
    """(norm, unit vector) of a finite vector.  The zero vector gives (0.0, zeros).  ``norm`` is
    inf when the true norm exceeds the largest float (components near 1e308); the unit vector is
    right all the same.  Plain floats: the atlas lookup calls this on every query."""
    vals = [float(v) for v in values]
    norm = math.hypot(*vals)        # scales internally: exact range from subnormals to 1e308
    if norm == 0.0:
        return 0.0, tuple(0.0 for _ in vals)
    if not sys.float_info.min <= norm < math.inf:
        # an overflowed or subnormal norm: divide by the largest |component| first
        scale = max(abs(v) for v in vals)
        vals = [v / scale for v in vals]
        return norm, tuple(v / math.hypot(*vals) for v in vals)
    return norm, tuple(v / norm for v in vals)


def norm_text(norm: float) -> str:
    """A norm for a message: '%.6g', and what an overflowed one means."""
    return f"{norm:.6g}" if math.isfinite(norm) else f"> {sys.float_info.max:.6g}"


def effective_force_direction(hand_orientation, force_direction) -> np.ndarray:
    """e_force as a unit vector; all-zero means -y_palm ("along the palm, pulling")."""
    e = np.asarray(force_direction, dtype=float)
    if e.shape != (3,) or not np.all(np.isfinite(e)):
        raise ValueError("force_direction must be 3 finite numbers")
    n = float(np.linalg.norm(e))
    if n == 0.0:
        return -quaternion_matrix(hand_orientation)[:, 1]
    return e / n
