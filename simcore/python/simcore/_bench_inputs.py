"""The fixed benchmark / test input set: the reference grip over several handles, pull down and
pull up, and force directions tilted away from the wall."""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from . import rotation
from ._api import EvaluationRequest, SimConfig, load_config, reference_placement, reference_request

# (handle preset, hand pitch about x_wall in degrees)
BENCH_HANDLES: Tuple[Tuple[str, float], ...] = (
    ("jug", 0.0), ("jug", 10.0), ("big_jug", 0.0), ("incut_20", 0.0), ("sloper_20", 0.0))
BENCH_TILTS_DEG: Tuple[float, ...] = (0.0, 20.0)


def benchmark_requests(cfg: Optional[SimConfig] = None) -> List[Tuple[str, EvaluationRequest]]:
    """(label, request) pairs: 5 handle/pitch cases x (pull down, pull up) x 2 force tilts = 20 inputs,
    at joints.yaml's ``benchmark_strength`` (fixed, so a recalibration does not move the benchmark).

    Pull down is the reference grip (fingers over the top face, e_force = (0, -cos b, sin b)).
    Pull up is the same grip rotated by pi about the wall normal through the handle centre
    (fingers hooked under the bottom face, e_force = (0, +cos b, sin b))."""
    cfg = cfg or load_config()
    out = []
    rz = (0.0, 0.0, 1.0, 0.0)  # rotation pi about z_wall
    for name, pitch in BENCH_HANDLES:
        hg = cfg.handle_geometry(name)
        qp = rotation.about_axis((1.0, 0.0, 0.0), math.radians(pitch))
        for pull in ("down", "up"):
            for tilt in BENCH_TILTS_DEG:
                b = math.radians(tilt)
                req = reference_request(cfg, handle=name, strength=float(cfg.joints["benchmark_strength"]))
                req.hand_orientation = tuple(rotation.multiply(qp, tuple(req.hand_orientation)))
                r0 = reference_placement(hg, cfg)
                if pull == "down":
                    req.palm_position_init = tuple(float(x) for x in r0)
                    req.force_direction = (0.0, -math.cos(b), math.sin(b))
                else:
                    req.palm_position_init = (float(-r0[0]), float(-r0[1]), float(r0[2]))
                    req.hand_orientation = tuple(rotation.multiply(rz, tuple(req.hand_orientation)))
                    req.force_direction = (0.0, math.cos(b), math.sin(b))
                out.append((f"{name}/pitch{pitch:g}/pull_{pull}/tilt{tilt:g}", req))
    return out


def force_angle_deg(e) -> float:
    """Angle between the horizontal plane and the force direction (paper Fig. 4), degrees."""
    e = np.asarray(e, dtype=float)
    return math.degrees(math.asin(abs(e[1]) / np.linalg.norm(e)))
