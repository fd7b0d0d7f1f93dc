"""Posture synergies: PCA of the climber posture database (paper section 2, Algorithm 2 inputs).

The optimiser does not search the 16 finger angles directly: as in the paper, eight climber
postures (``config/postures.yaml``) are reduced by principal component analysis to seven
synergies, and a grip is ``angles = mean + sum_i c_i * sigma_i * v_i`` clipped to the range of
motion (``config/joints.yaml``). ``sigma_i`` is the standard deviation of the database along
synergy ``v_i``, so the coefficients ``c_i`` are normalised: ``c = 0`` is the mean posture and
``|c_i| = 1`` is one standard deviation along a synergy.

Pure numpy + PyYAML; no ROS. simcore supplies the joint names; :mod:`hand_grip_node.core.config`
finds and reads the config folder.
"""

from __future__ import annotations

import math
import os
from typing import Mapping, Sequence

import numpy as np
# The 16 joints in docs/design.md order: one list for the simulator and everything built on it.
from simcore import JOINT_NAMES

from ..core.config import load_yaml

_FINGER_GROUPS = (("index", 3), ("middle", 3), ("ring", 3), ("little", 3), ("thumb", 4))


def _to_rad(value: float, unit: str) -> float:
    if unit in ("deg", "degree", "degrees"):
        return math.radians(float(value))
    if unit in ("rad", "radian", "radians"):
        return float(value)
    raise ValueError(f"unknown angle unit {unit!r} (deg or rad)")


def load_rom(config_dir: str | os.PathLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Joint range of motion (lower, upper) in radians, docs/design.md order, from ``joints.yaml``.

    Accepts per-joint entries with ``lower``/``upper``, ``min``/``max`` or ``rom: [lo, hi]``
    (optionally ``*_deg`` keys), and a top-level or per-joint ``angle_unit``/``unit``.
    """
    data = load_yaml("joints.yaml", config_dir)
    joints = data.get("joints", data)
    default_unit = str(data.get("angle_unit", data.get("unit", "deg")))
    if isinstance(joints, list):
        joints = {j["name"]: j for j in joints}
    lower = np.empty(len(JOINT_NAMES))
    upper = np.empty(len(JOINT_NAMES))
    for i, name in enumerate(JOINT_NAMES):
        if name not in joints:
            raise ValueError(f"joints.yaml: joint {name!r} missing")
        entry = joints[name]
        unit = str(entry.get("angle_unit", entry.get("unit", default_unit)))
        lo = hi = None
        for lo_key, hi_key, key_unit in (
            ("lower_deg", "upper_deg", "deg"), ("min_deg", "max_deg", "deg"),
            ("lower", "upper", unit), ("min", "max", unit),
        ):
            if lo_key in entry and hi_key in entry:
                lo, hi = _to_rad(entry[lo_key], key_unit), _to_rad(entry[hi_key], key_unit)
                break
        if lo is None:
            for key, key_unit in (("rom_deg", "deg"), ("rom", unit), ("limits_deg", "deg"),
                                  ("limits", unit), ("range_deg", "deg"), ("range", unit)):
                if key in entry:
                    lo, hi = (_to_rad(v, key_unit) for v in entry[key])
                    break
        if lo is None:
            raise ValueError(f"joints.yaml: no range of motion for {name!r}")
        lower[i], upper[i] = lo, hi
    return lower, upper


def _posture_angles(entry: Mapping, unit: str, name: str) -> np.ndarray:
    angles = entry["angles"]
    if isinstance(angles, Mapping):
        flat: list[float] = []
        for group, count in _FINGER_GROUPS:
            values = angles[group]
            if len(values) != count:
                raise ValueError(f"posture {name!r}: {group} needs {count} angles")
            flat.extend(values)
    else:
        flat = list(angles)
    if len(flat) != len(JOINT_NAMES):
        raise ValueError(f"posture {name!r}: {len(flat)} angles, expected {len(JOINT_NAMES)}")
    return np.array([_to_rad(v, unit) for v in flat])


class PostureSynergies:
    """PCA synergies of a posture database.

    ``angles(c) = clip(mean + components.T @ (c * sigma), lower, upper)``.
    """

    def __init__(self, postures: np.ndarray, names: Sequence[str],
                 n_components: int, lower: np.ndarray | None = None,
                 upper: np.ndarray | None = None):
        postures = np.asarray(postures, dtype=float)
        if postures.ndim != 2 or postures.shape[1] != len(JOINT_NAMES):
            raise ValueError(f"postures must be (n, {len(JOINT_NAMES)}), got {postures.shape}")
        if not 1 <= n_components <= postures.shape[0] - 1:
            raise ValueError(f"n_components={n_components} needs at least {n_components + 1} postures")
        self.postures = postures
        self.posture_names = tuple(names)
        self.lower = np.full(len(JOINT_NAMES), -np.inf) if lower is None else np.asarray(lower, float)
        self.upper = np.full(len(JOINT_NAMES), np.inf) if upper is None else np.asarray(upper, float)
        self.mean = postures.mean(axis=0)
        centred = postures - self.mean
        _, singular, vt = np.linalg.svd(centred, full_matrices=False)
        self.sigma = singular[:n_components] / math.sqrt(postures.shape[0] - 1)
        if np.any(self.sigma <= 1e-9 * max(1.0, float(self.sigma[0]))):
            raise ValueError("posture database is degenerate: fewer than "
                             f"{n_components} independent synergies")
        self.components = vt[:n_components]          # (k, 16), orthonormal rows
        self.explained_variance_ratio = singular[:n_components] ** 2 / np.sum(singular ** 2)

    @classmethod
    def from_config(cls, config_dir: str | os.PathLike | None = None) -> "PostureSynergies":
        """Build from ``postures.yaml`` and the ROM of ``joints.yaml`` in the config folder."""
        data = load_yaml("postures.yaml", config_dir)
        unit = str(data["angle_unit"])
        entries = data["postures"]
        names = list(entries)
        postures = np.array([_posture_angles(entries[n], unit, n) for n in names])
        lower, upper = load_rom(config_dir)
        return cls(postures, names, int(data["n_components"]), lower, upper)

    @property
    def n_components(self) -> int:
        return int(self.components.shape[0])

    def angles(self, coefficients: Sequence[float]) -> np.ndarray:
        """The 16 target angles (rad) of normalised synergy coefficients, clipped to the ROM."""
        c = np.asarray(coefficients, dtype=float)
        if c.shape != (self.n_components,):
            raise ValueError(f"coefficients must have {self.n_components} values, got {c.shape}")
        return np.clip(self.mean + (c * self.sigma) @ self.components, self.lower, self.upper)

    def coefficients_of(self, angles: Sequence[float]) -> np.ndarray:
        """The normalised coefficients whose (unclipped) synergy combination is nearest ``angles``."""
        a = np.asarray(angles, dtype=float)
        if a.shape != (len(JOINT_NAMES),):
            raise ValueError(f"angles must have {len(JOINT_NAMES)} values, got {a.shape}")
        return (self.components @ (a - self.mean)) / self.sigma

    def posture(self, name: str) -> np.ndarray:
        """The database angles (rad) of the posture called ``name``."""
        return self.postures[self.posture_names.index(name)].copy()
