"""Every rotation of the project's Python code: quaternions (x, y, z, w), matrices, axis angles,
and the norm of a vector that neither overflows nor underflows (unit vectors of any finite input).

One module so that the convention (Hamilton product, scalar last, active rotations, wall frame
as in docs/design.md) is written once; simcore's own Python and hand_grip_node both use it
(simcore cannot import hand_grip_node). The C++ core has its own copy in simcore/src.

scipy's ``Rotation`` does what is only drawn (:func:`axis_matrix`, the TF of the thumb's massless
link). The functions whose results become simulation inputs stay written out: scipy agrees with
them within 5e-16 on the benchmark inputs (test_rotation.py checks every one against scipy within
1e-12), but not to the bit, and F_max of a chaotic grip moves by per cents for one ulp of input.
Measured on the 20 benchmark inputs: ``rotate`` (the default e_force = -y_palm) differs in the last
bit for 2, ``matrix`` (the search's start positions) for 2, ``from_matrix`` (the atlas poses, whose
seeds hang on them bit for bit) for 4; on 2000 random inputs ``multiply`` for 1826 and
``about_axis`` for 1489 (bit-identical on the benchmark's).
"""
from __future__ import annotations

import math
import sys
from typing import Sequence, Tuple

import numpy as np

Quaternion = Tuple[float, float, float, float]
IDENTITY: Quaternion = (0.0, 0.0, 0.0, 1.0)


def multiply(a: Sequence[float], b: Sequence[float]) -> Quaternion:
    """Hamilton product a * b (apply b first, then a)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def conjugate(q) -> np.ndarray:
    """The inverse rotation of unit quaternions q (broadcasts over leading axes)."""
    return np.asarray(q, dtype=float) * np.array([-1.0, -1.0, -1.0, 1.0])


def rotate(q, v) -> np.ndarray:
    """v rotated by the unit quaternion q; both broadcast over leading axes."""
    q = np.asarray(q, dtype=float)
    u, w = q[..., :3], q[..., 3:]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def about_axis(axis: Sequence[float], angle: float) -> Quaternion:
    """The rotation by ``angle`` (rad) about the unit vector ``axis``."""
    s = math.sin(0.5 * angle)
    return (float(axis[0]) * s, float(axis[1]) * s, float(axis[2]) * s, math.cos(0.5 * angle))


def z_to(d: Sequence[float]) -> Quaternion:
    """The shortest rotation taking +z onto the unit vector ``d`` (pi about x for d = -z)."""
    d = np.asarray(d, dtype=float)
    c = float(d[2])
    if c < -1 + 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    q = np.array([-d[1], d[0], 0.0, 1.0 + c])           # (z x d, 1 + z . d), then normalised
    q /= np.linalg.norm(q)
    return tuple(float(x) for x in q)


def matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix of a quaternion; normalises it; raises on a zero or non-finite one."""
    q = np.asarray(q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError("hand_orientation must be 4 finite numbers (x, y, z, w)")
    n = float(np.linalg.norm(q))
    if n < 1e-9:
        raise ValueError("hand_orientation is a zero quaternion")
    x, y, z, w = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def from_matrix(m: np.ndarray) -> Quaternion:
    """Quaternion, w >= 0, of a rotation matrix (Shepperd: the largest of 4 terms)."""
    m = np.asarray(m, dtype=float)
    terms = [1.0 + m[0, 0] - m[1, 1] - m[2, 2], 1.0 - m[0, 0] + m[1, 1] - m[2, 2],
             1.0 - m[0, 0] - m[1, 1] + m[2, 2], 1.0 + m[0, 0] + m[1, 1] + m[2, 2]]
    k = int(np.argmax(terms))
    half = 0.5 * math.sqrt(terms[k])
    skew = (m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])    # 4 w (x, y, z)
    sym = {(0, 1): m[0, 1] + m[1, 0], (0, 2): m[0, 2] + m[2, 0], (1, 2): m[1, 2] + m[2, 1]}
    q = [0.0, 0.0, 0.0, 0.0]
    q[k] = half
    for j in range(4):
        if j == k:
            continue
        if k == 3:
            q[j] = skew[j] / (4.0 * half)
        elif j == 3:
            q[j] = skew[k] / (4.0 * half)
        else:
            q[j] = sym[(min(j, k), max(j, k))] / (4.0 * half)
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return tuple(float(v) for v in q)


def axis_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation matrix by ``angle`` (rad) about the unit vector ``axis`` (scipy's rotation vector)."""
    from scipy.spatial.transform import Rotation  # noqa: PLC0415 - only drawing needs it

    return Rotation.from_rotvec(np.asarray(axis, dtype=float) * float(angle)).as_matrix()


def principal(axis: str, angle: float) -> np.ndarray:
    """Rotation matrix by ``angle`` (rad) about the frame's own x, y or z axis, written out, so
    that cos and sin enter unrounded (the atlas' case seeds depend on its poses bit for bit)."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == "x":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == "y":
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    if axis == "z":
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    raise ValueError(f"axis must be 'x', 'y' or 'z', got {axis!r}")


def rpy(m: np.ndarray) -> tuple:
    """URDF roll-pitch-yaw (fixed x, y, z) of a rotation matrix."""
    pitch = math.asin(max(-1.0, min(1.0, -m[2, 0])))
    if abs(m[2, 0]) < 1 - 1e-9:
        return math.atan2(m[2, 1], m[2, 2]), pitch, math.atan2(m[1, 0], m[0, 0])
    return math.atan2(-m[1, 2], m[1, 1]), pitch, 0.0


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
