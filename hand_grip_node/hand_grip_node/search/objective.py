"""Eq. 2 of the paper, the fitness CMA-ES minimises, with the failure penalty.

``f = |r_init - r_final| * travel_scale - F_max * w_fingertips``

``w_fingertips`` depends on how many fingertips touch the handle (1.0 for five, lower for
fewer); ``travel_scale`` converts metres of palm travel into newtons. A failed evaluation
(status != OK) gets ``penalty_base + penalty_travel_scale * travel - penalty_progress * progress``:
large, growing with the distance travelled and falling with the progress the simulation made,
so CMA-ES can climb out of failing regions. All constants live in ``config/optimiser.yaml``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from ..core.config import FINITE, Settings, rule

STATUS_OK = 0


@dataclass(frozen=True)
class Objective(Settings):
    """Eq. 2 with its constants (all from ``objective:`` of ``config/optimiser.yaml``); call
    ``value(request_palm_init, result)``."""

    FILE: ClassVar[str] = "optimiser.yaml"
    SECTION: ClassVar[str] = "objective"

    travel_scale: float = rule(FINITE)               # N per m of palm travel
    fingertip_weight: Mapping[int, float] = rule((
        lambda w: {int(k): float(v) for k, v in dict(w).items()}, lambda w: len(w) > 0,
        "a non-empty {fingertips: weight} table"))
    penalty_base: float = rule(FINITE)
    penalty_travel_scale: float = rule(FINITE)       # per m
    penalty_progress: float = rule(FINITE)           # per unit of progress (0..1)

    def weight(self, fingertips: int) -> float:
        """w_fingertips for ``fingertips`` in contact (clamped to the table's range)."""
        keys = sorted(self.fingertip_weight)
        n = min(max(int(fingertips), keys[0]), keys[-1])
        while n not in self.fingertip_weight:   # a gap in the table: take the next lower entry
            n -= 1
        return float(self.fingertip_weight[n])

    def success_value(self, travel: float, max_force: float, fingertips: int) -> float:
        """Eq. 2 for an evaluation that succeeded."""
        return float(travel) * self.travel_scale - float(max_force) * self.weight(fingertips)

    def failure_value(self, travel: float, progress: float) -> float:
        """The penalty of a failed evaluation (always above every plausible success)."""
        travel = float(travel) if math.isfinite(travel) else 1.0
        progress = min(max(float(progress), 0.0), 1.0) if math.isfinite(progress) else 0.0
        travel = min(travel, 1.0)  # a diverged simulation can report any distance: cap at 1 m
        return (self.penalty_base + self.penalty_travel_scale * travel
                - self.penalty_progress * progress)

    def value(self, palm_position_init: Sequence[float], result: Any) -> float:
        """f for one simcore result (anything with status, max_force, palm_position,
        fingertips_in_contact and progress attributes)."""
        travel = palm_travel(palm_position_init, result)
        if int(result.status) != STATUS_OK:
            return self.failure_value(travel, result.progress)
        force = float(result.max_force)
        if not math.isfinite(force) or not math.isfinite(travel):
            return self.failure_value(travel, result.progress)
        return self.success_value(travel, force, int(result.fingertips_in_contact))


def palm_travel(palm_position_init: Sequence[float], result: Any) -> float:
    """|r_init - r_final| in metres."""
    final = np.asarray(result.palm_position, dtype=float)
    return float(np.linalg.norm(np.asarray(palm_position_init, dtype=float) - final))
