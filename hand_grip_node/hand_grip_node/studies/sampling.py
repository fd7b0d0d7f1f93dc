"""The seeded case sampler of the Table 2 reproduction (paper section 3).

"The orientation of the hand with respect to the climbing wall handle has been limited to
scenarios that only allow pulling down and pulling up from various angles. Pulling sideways is
not allowed." and "Force is presumed to act along the palm in a pulling direction."

A case is a hand orientation whose pull (e_force = -y_palm) lies in the wall's vertical plane
(no x component: never sideways), tilted ``pull_angle`` out of the wall plane, pulling down or up,
with the palm facing the wall and twisted by ``twist`` about the pull axis: the pose of
:func:`hand_grip_node.studies.atlas.spec.case_pose` with no sideways, palmar or radial turn. Case ``i`` depends
only on (seed, i), so ``--cases K`` is exactly the first K cases of the full set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..core.config import INTEGER, Settings, count_rule, finite, rule
from .atlas.spec import case_pose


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


_DEGREES = (lambda r: tuple(float(v) for v in r),
            lambda r: len(r) == 2 and all(map(math.isfinite, r)) and r[0] <= r[1],
            "a range [low, high] (deg)")


@dataclass(frozen=True)
class SamplerSettings(Settings):
    """The Table 2 sampler; every field from ``sampler:`` of ``config/optimiser.yaml``."""

    FILE: ClassVar[str] = "optimiser.yaml"
    SECTION: ClassVar[str] = "sampler"

    cases: int = rule(count_rule(0))
    seed: int = rule(INTEGER)
    pull_up_probability: float = rule((float, finite(0.0, 1.0), "in [0, 1]"))
    pull_angle_deg: tuple = rule(_DEGREES)   # [low, high] of the pull out of the wall plane
    twist_deg: tuple = rule(_DEGREES)        # [low, high] of the palm's twist about the pull


def sample_case(index: int, settings: SamplerSettings) -> Case:
    rng = np.random.default_rng([int(settings.seed), int(index)])
    pull_up = bool(rng.random() < settings.pull_up_probability)
    lo, hi = (math.radians(v) for v in settings.pull_angle_deg)
    angle = float(rng.uniform(lo, hi))
    tlo, thi = (math.radians(v) for v in settings.twist_deg)
    twist = float(rng.uniform(tlo, thi))
    # the atlas' pose with no sideways, palmar or radial turn is exactly this sampler's case
    quat, e = case_pose("up" if pull_up else "down", math.degrees(angle), math.degrees(twist))
    return Case(index, pull_up, angle, twist, quat, e)


def sample_cases(n: int | None = None, settings: SamplerSettings | None = None) -> list[Case]:
    """The first ``n`` cases (default: ``settings.cases``) of the seeded sample."""
    settings = settings or SamplerSettings.from_config()
    n = settings.cases if n is None else int(n)
    return [sample_case(i, settings) for i in range(n)]
