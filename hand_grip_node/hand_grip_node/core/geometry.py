"""Norms of finite vectors that neither overflow nor underflow (issue 12).

``sqrt(sum(v * v))`` squares each component first: components beyond ~1e154 overflow to inf and
below ~1e-154 underflow to 0, so ``(1e-170, 0, 0)`` looked like the zero vector and
``(0, 1e200, 0)`` like an infinite one.  ``math.hypot`` scales before squaring; where even the
norm overflows (or is subnormal) the components are divided by the largest |component| first,
so the unit vector is right for every finite input.  No ROS in here:
the node's validation (:mod:`messages`) and the atlas lookup (:mod:`atlas`) both use it.
"""
from __future__ import annotations

import math
import sys
from typing import Sequence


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
