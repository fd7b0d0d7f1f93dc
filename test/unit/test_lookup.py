"""Grip atlas lookup (issue 6): exact at atlas points, linear between neighbours, outside flagged,
pose coordinates invert the case poses (lookup latency: bench_atlas.py)."""

import itertools

import numpy as np
import pytest

from hand_grip_node.studies.atlas import spec as atlas_spec
from hand_grip_node.studies.lookup import GripAtlas

ANGLES = (0.0, 20.0, 40.0, 60.0)
TWISTS = (-15.0, 0.0, 15.0)


def force_of(direction, angle, twist):
    return (150.0 if direction == "down" else 120.0) - 1.2 * angle + 0.5 * twist


def grid_rows(failed=()):
    rows = []
    for i, (d, a, t) in enumerate(itertools.product(("down", "up"), ANGLES, TWISTS)):
        q, e = atlas_spec.case_pose(d, a, t)
        ok = (d, a, t) not in failed
        rows.append({"case_index": i, "handle": "jug", "gravity": False, "strength": 1.0,
                     "direction": d, "pull_angle_deg": a, "twist_deg": t, "pull_side_deg": 0.0,
                     "pull_palmar_deg": 0.0, "pull_radial_deg": 0.0, "hand_orientation": q,
                     "force_direction": e, "success": ok,
                     "max_force": force_of(d, a, t) if ok else 0.0})
    return rows


@pytest.fixture(scope="module")
def grid():
    return GripAtlas(grid_rows(), {"default_handle": "jug"})


def test_case_pose_round_trips_through_pose_coordinates():
    rng = np.random.default_rng(1)
    for _ in range(300):
        d = str(rng.choice(["down", "up"]))
        a, s, t, p, r = rng.uniform(-80, 80), rng.uniform(-50, 50), rng.uniform(-170, 170), \
            rng.uniform(-80, 80), rng.uniform(-170, 170)
        q, e = atlas_spec.case_pose(d, a, t, s, p, r)
        c = atlas_spec.pose_coordinates(q, e)
        assert c["direction"] == d
        got = [c[k] for k in ("pull_angle_deg", "pull_side_deg", "twist_deg", "pull_palmar_deg",
                              "pull_radial_deg")]
        assert got == pytest.approx([a, s, t, p, r], abs=1e-7)
        # all-zero force direction = -y_palm: the same coordinates when the pull is along the palm
        q0, e0 = atlas_spec.case_pose(d, a, t, s)
        c0 = atlas_spec.pose_coordinates(q0, (0.0, 0.0, 0.0))
        assert c0["pull_palmar_deg"] == pytest.approx(0.0, abs=1e-7)
        assert c0["twist_deg"] == pytest.approx(t, abs=1e-7)


def test_atlas_points_are_returned_exactly(grid):
    for row in grid.rows:
        got = grid.lookup(row["hand_orientation"], row["force_direction"])
        assert got.success and got.inside
        assert got.max_force == pytest.approx(row["max_force"], rel=1e-12)
        assert got.distance == pytest.approx(0.0, abs=1e-9)
        assert got.grip["case_index"] == row["case_index"]


def test_interpolates_between_two_known_cases_within_their_range(grid):
    for frac in (0.25, 0.75, 0.9):
        angle = 20.0 + 20.0 * frac
        q, e = atlas_spec.case_pose("down", angle, 0.0)
        got = grid.lookup(q, e)
        lo, hi = force_of("down", 40.0, 0.0), force_of("down", 20.0, 0.0)
        assert got.success and got.inside and lo <= got.max_force <= hi
        assert got.max_force == pytest.approx(force_of("down", angle, 0.0), rel=1e-9)   # linear
        assert got.grip["pull_angle_deg"] == (20.0 if frac < 0.5 else 40.0)
    q, e = atlas_spec.case_pose("up", 10.0, 7.5)        # a cell: bilinear of four cases
    assert grid.lookup(q, e).max_force == pytest.approx(force_of("up", 10.0, 7.5), rel=1e-9)


@pytest.mark.parametrize("pose, axis", [
    (dict(direction="down", pull_angle_deg=70.0, twist_deg=0.0), "pull_angle_deg"),
    (dict(direction="up", pull_angle_deg=20.0, twist_deg=25.0), "twist_deg"),
    (dict(direction="down", pull_angle_deg=20.0, twist_deg=0.0, pull_side_deg=10.0),
     "pull_side_deg"),
    (dict(direction="down", pull_angle_deg=20.0, twist_deg=0.0, pull_palmar_deg=5.0),
     "pull_palmar_deg"),
])
def test_queries_outside_are_flagged_not_extrapolated(grid, pose, axis):
    q, e = atlas_spec.case_pose(**pose)
    got = grid.lookup(q, e)
    assert not got.inside and not got.success and got.max_force == 0.0
    assert axis in got.message and "outside" in got.message
    assert got.grip is not None and got.distance > 0.0


def test_unknown_handle_and_gravity_are_outside(grid):
    q, e = atlas_spec.case_pose("down", 20.0, 0.0)
    for kwargs in (dict(handle="crimp_15"), dict(gravity=True)):
        got = grid.lookup(q, e, **kwargs)
        assert not got.inside and not got.success and "no cases" in got.message
    assert grid.lookup(q, e, handle="jug").success          # "" and the name: the same handle
    assert not grid.lookup(q, e, strength=1.5).inside        # strength sampled only at 1.0


def test_failed_cases_are_left_out_of_the_interpolation():
    failed_atlas = GripAtlas(grid_rows(failed={("down", 40.0, 0.0)}))
    q, e = atlas_spec.case_pose("down", 30.0, 0.0)
    got = failed_atlas.lookup(q, e)
    assert got.success and got.max_force == pytest.approx(force_of("down", 20.0, 0.0))
    assert "failed" in got.message
    q, e = atlas_spec.case_pose("down", 40.0, 0.0)                # exactly on the failed case
    got = failed_atlas.lookup(q, e)
    assert got.inside and not got.success and got.max_force == 0.0
    assert got.grip["success"]                               # the nearest successful grip


def test_scattered_atlas_uses_inverse_distance_weights():
    rng = np.random.default_rng(3)
    rows = []
    for i in range(40):
        a, t = rng.uniform(0, 60), rng.uniform(-15, 15)
        q, e = atlas_spec.case_pose("down", a, t)
        rows.append({"case_index": i, "handle": "jug", "gravity": False, "strength": 1.0,
                     "direction": "down", "pull_angle_deg": a, "twist_deg": t,
                     "hand_orientation": q, "force_direction": e, "success": True,
                     "max_force": force_of("down", a, t)})
    scattered = GripAtlas(rows)
    assert all(g.grid is None for g in scattered.groups.values())
    for row in rows[:5]:
        assert scattered.lookup(row["hand_orientation"], row["force_direction"]).max_force == \
            pytest.approx(row["max_force"], rel=1e-12)
    q, e = atlas_spec.case_pose("down", 30.0, 0.0)
    got = scattered.lookup(q, e)
    forces = [r["max_force"] for r in rows]
    assert got.inside and min(forces) <= got.max_force <= max(forces)
