"""The seeded case sampler of the Table 2 reproduction (paper section 3).

"The orientation of the hand with respect to the climbing wall handle has been limited to
scenarios that only allow pulling down and pulling up from various angles. Pulling sideways is
not allowed." and "Force is presumed to act along the palm in a pulling direction."

A case is a hand orientation whose pull (e_force = -y_palm) lies in the wall's vertical plane
(no x component: never sideways), tilted ``pull_angle`` out of the wall plane, pulling down or up,
with the palm facing the wall and twisted by ``twist`` about the pull axis. Case ``i`` depends
only on (seed, i), so ``--cases K`` is exactly the first K cases of the full set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .synergies import load_yaml


@dataclass(frozen=True)
class Case:
    index: int
    pull_up: bool
    pull_angle: float           # rad, angle of e_force out of the wall plane (0 = along the wall)
    twist: float                # rad, palm rotation about the pull axis
    hand_orientation: tuple     # quaternion (x, y, z, w) of the palm in the wall frame
    force_direction: tuple      # unit e_force, wall frame (= -y_palm)

    @property
    def direction(self) -> str:
        return "up" if self.pull_up else "down"


@dataclass(frozen=True)
class SamplerSettings:
    cases: int = 57
    seed: int = 2020
    pull_up_probability: float = 0.5
    pull_angle_deg: tuple = (0.0, 40.0)
    twist_deg: tuple = (-15.0, 15.0)

    @classmethod
    def from_config(cls, config_dir=None, **overrides) -> "SamplerSettings":
        data = dict(load_yaml("optimiser.yaml", config_dir).get("sampler", {}))
        data.update({k: v for k, v in overrides.items() if v is not None})
        for key in ("pull_angle_deg", "twist_deg"):
            if key in data:
                data[key] = tuple(float(v) for v in data[key])
        return cls(**data)


def matrix_quaternion(m: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation matrix (w >= 0)."""
    m = np.asarray(m, dtype=float)
    t = np.trace(m)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    q = np.array(q)
    q /= np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return tuple(float(v) for v in q)


def hand_pose(pull_up: bool, pull_angle: float, twist: float = 0.0):
    """(quaternion, e_force) of a palm facing the wall, pulled along -y_palm.

    Pull down: e_force = (0, -cos a, sin a), fingers pointing up the wall;
    pull up: e_force = (0, cos a, sin a), fingers pointing down. The palm normal z_palm faces the
    wall (the component of -z_wall perpendicular to y_palm), then the palm twists about y_palm.
    """
    c, s = math.cos(pull_angle), math.sin(pull_angle)
    if pull_up:
        e = np.array([0.0, c, s])
        z = np.array([0.0, s, -c])
    else:
        e = np.array([0.0, -c, s])
        z = np.array([0.0, -s, -c])
    y = -e
    x = np.cross(y, z)
    base = np.column_stack([x, y, z])
    ct, st = math.cos(twist), math.sin(twist)
    twist_about_y = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rot = base @ twist_about_y              # rotation about the palm's own y axis
    return matrix_quaternion(rot), tuple(float(v) for v in e)


def sample_case(index: int, settings: SamplerSettings) -> Case:
    rng = np.random.default_rng([int(settings.seed), int(index)])
    pull_up = bool(rng.random() < settings.pull_up_probability)
    lo, hi = (math.radians(v) for v in settings.pull_angle_deg)
    angle = float(rng.uniform(lo, hi))
    tlo, thi = (math.radians(v) for v in settings.twist_deg)
    twist = float(rng.uniform(tlo, thi))
    quat, e = hand_pose(pull_up, angle, twist)
    return Case(index, pull_up, angle, twist, quat, e)


def sample_cases(n: int | None = None, settings: SamplerSettings | None = None) -> list[Case]:
    """The first ``n`` cases (default: ``settings.cases``) of the seeded sample."""
    settings = settings or SamplerSettings.from_config()
    n = settings.cases if n is None else int(n)
    return [sample_case(i, settings) for i in range(n)]
