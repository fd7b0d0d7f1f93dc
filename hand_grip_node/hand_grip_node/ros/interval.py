"""The interval of an answer's F_max, as the result and lookup messages carry it
(``max_force_lower``, ``max_force_upper``). Plain Python: the CLI's atlas lookup uses it
without loading any ROS message."""
from __future__ import annotations

import math


def force_interval(forces, answer: float) -> dict:
    """The smallest and the largest of the runs' forces that held (``forces`` [N]; 0 = none
    held), widened to include the answer itself; the answer alone when none held."""
    held = [float(f) for f in forces if f > 0 and math.isfinite(f)]
    answer = float(answer)
    return {"max_force_lower": min(held + [answer]) if held else answer,
            "max_force_upper": max(held + [answer]) if held else answer}
