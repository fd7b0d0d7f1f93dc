"""Norms of finite vectors that neither overflow nor underflow (issue 12).

``sqrt(sum(v * v))`` squares each component first: components beyond ~1e154 overflow to inf and
below ~1e-154 underflow to 0, so ``(1e-170, 0, 0)`` looked like the zero vector and
``(0, 1e200, 0)`` like an infinite one.  Dividing by the largest |component| first keeps every
square in [0, 1]; the norm is then that scale times a number in [1, sqrt(n)].  No ROS in here:
the node's validation (:mod:`messages`) and the atlas lookup (:mod:`atlas`) both use it.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def scaled_norm(values: Sequence[float]) -> tuple[float, np.ndarray]:
    """(norm, unit vector) of a finite vector.  The zero vector gives (0.0, zeros).  ``norm`` is
    inf when the true norm exceeds the largest float (components near 1e308); the unit vector is
    right all the same."""
    arr = np.asarray(values, dtype=float)
    scale = float(np.max(np.abs(arr))) if arr.size else 0.0
    if scale == 0.0:
        return 0.0, np.zeros_like(arr)
    scaled = arr / scale
    length = math.sqrt(float(np.dot(scaled, scaled)))   # in [1, sqrt(len(arr))]
    return scale * length, scaled / length


def norm_text(norm: float) -> str:
    """A norm for a message: '%.6g', and what an overflowed one means."""
    return f"{norm:.6g}" if math.isfinite(norm) else f"> {np.finfo(float).max:.6g}"
