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


ANSWER = "the answer's grip"   # what a search's measurement measured


def measured_summary(measurement, grip: str = ANSWER) -> dict | None:
    """A ForceMeasurement (FindMaxForce result, SearchOutcome, EvaluateGrip response) as plain
    data for people, or None where nothing was measured (a canceled search, no grip, a bag from
    before it existed, an evaluation not asked to); ``grip`` names what was measured."""
    if measurement is None or not int(getattr(measurement, "draws", 0)):
        return None
    return {"measured_force_N": round(float(measurement.force), 3),
            "measured_force_interval_N": [round(float(measurement.force_lower), 3),
                                          round(float(measurement.force_upper), 3)],
            "confidence": float(measurement.confidence), "quantile": float(measurement.quantile),
            "draws": int(measurement.draws), "qualifying": int(measurement.qualifying),
            "palm_noise_mm": round(1e3 * float(measurement.palm_noise), 4),
            "finger_noise_deg": round(math.degrees(float(measurement.angle_noise)), 4),
            "is": f"{grip} placed with a hand's placement noise, on draws no search selected "
                  "on: the quantile of their F_max (0 N where a draw fails or breaks a "
                  "grip rule) and its interval"}
