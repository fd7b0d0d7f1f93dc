"""`hand-grip reproduce --cases 3` (issue 4): CSV, Table 2 text and PNGs from a small run."""

import csv
import json

import pytest

from hand_grip_node.studies import reproduce
from hand_grip_node.studies.sampling import SamplerSettings, sample_cases

pytestmark = pytest.mark.slow


def test_sampler_is_seeded_prefix_stable_and_never_sideways():
    settings = SamplerSettings.from_config()
    full = sample_cases(None, settings)
    assert len(full) == settings.cases == 57
    assert sample_cases(3, settings) == full[:3]
    assert {c.direction for c in full} == {"up", "down"}
    for c in full:
        assert c.force_direction[0] == 0.0                       # no sideways pull
        assert (c.force_direction[1] > 0) == c.pull_up
        assert c.force_direction[2] >= 0.0                       # never into the wall


def test_reproduce_three_cases_writes_csv_table_and_pngs(tmp_path, capsys):
    out = tmp_path / "repro"
    code = reproduce.main(["--cases", "3", "--max-evaluations", "20", "--population", "6",
                           "--out", str(out), "--quiet"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "Gravity included" in printed and "Gravity not included" in printed
    assert "108.8" in printed                                    # the paper's numbers beside ours
    rows = list(csv.DictReader(open(out / "cases.csv", encoding="utf-8")))
    assert len(rows) == 6 and {r["gravity"] for r in rows} == {"0", "1"}
    assert (out / "table2.txt").read_text(encoding="utf-8").count("Failures") == 1
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert set(summary["gravity"]) == {"off", "on"}
    for name in ("force_vs_angle.png", "grip_weakest.png", "grip_strongest.png"):
        if name.startswith("grip") and not any(r["success"] == "1" for r in rows):
            continue
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_help_documents_the_angle_ranges(capsys):
    with pytest.raises(SystemExit):
        reproduce.main(["--help"])
    text = capsys.readouterr().out
    assert "sideways" in text and "deg" in text and "--cases" in text
