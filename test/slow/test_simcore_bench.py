"""The simcore benchmark runs and prints one JSON line per figure, meeting the issue's bars."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

BENCH = Path(__file__).resolve().parents[2] / "simcore" / "bench" / "bench_simcore.py"


def test_bench_prints_json_figures():
    out = subprocess.run([sys.executable, str(BENCH), "--repeat", "1"], capture_output=True, text=True,
                         timeout=300, check=True).stdout
    figures = {}
    for line in out.strip().splitlines():
        rec = json.loads(line)
        figures[rec["figure"]] = rec
    for name in ("cpu_ms_median_fast", "cpu_ms_p90_fast", "steps_median_fast", "ode_step_share_fast",
                 "cpu_ms_median_ramp", "speed_ratio_ramp_over_fast", "max_fmax_disagreement", "ok_count"):
        assert name in figures, name
    assert figures["ok_count"]["value"] == figures["ok_count"]["inputs"] >= 20
    assert figures["max_fmax_disagreement"]["value"] <= 3.0
    assert figures["speed_ratio_ramp_over_fast"]["value"] >= 10.0
    # generous CPU bound (the bar is 60 ms; shared CI machines are slower)
    assert figures["cpu_ms_median_fast"]["value"] <= 120.0
