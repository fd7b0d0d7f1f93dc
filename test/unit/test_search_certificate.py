"""Issue 10, deliverable 4: the physics certificate on every OK evaluation of seeded searches and
on every best grip (the Dantzig friction artefact appeared only where CMA-ES searched, never on
the reference targets). The bars are config/certificate.yaml's ``acceptance:``.

Six inputs of the benchmark set (two with gravity), each searched with its own seed and a small
budget (a placement probe plus three generations of a population of eight)."""
import math

import numpy as np
import pytest

import simcore
from hand_grip_node.search.optimiser import SearchSettings, find_max_force

# (benchmark label, gravity, seed)
INPUTS = (
    ("jug/pitch0/pull_down/tilt0", False, 1),
    ("jug/pitch10/pull_up/tilt20", False, 2),
    ("big_jug/pitch0/pull_down/tilt20", False, 3),
    ("incut_20/pitch0/pull_up/tilt0", False, 4),
    ("sloper_20/pitch0/pull_down/tilt0", True, 5),
    ("sloper_20/pitch0/pull_up/tilt0", True, 6),
)
POPULATION = 8
BUDGET = 1 + 3 * POPULATION          # the placement probe, then three generations
FIELDS = ("friction_ratio_pyramid", "force_residual", "torque_ratio", "torque_mismatch",
          "joint_off_axis", "joint_separation", "static_ratio")


@pytest.fixture(scope="module")
def requests(cfg):
    return dict(simcore.benchmark_requests(cfg))


def search_evaluations(cfg, request, gravity: bool, seed: int):
    """(every OK result of the search, the best result) of one seeded small search."""
    seen = []
    settings = SearchSettings.from_config(max_evaluations=BUDGET, population_size=POPULATION,
                                          seed=seed, workers=2)
    outcome = find_max_force(request.hand_orientation, request.force_direction, gravity=gravity,
                             handle=request.handle, settings=settings, config=cfg,
                             on_evaluation=lambda req, res, value: seen.append(res))
    return [r for r in seen if r.ok], outcome


@pytest.mark.parametrize("label,gravity,seed", INPUTS, ids=[i[0] for i in INPUTS])
def test_certificate_holds_on_every_search_evaluation(cfg, requests, label, gravity, seed):
    bars = simcore.certificate.settings(cfg).acceptance
    ok, outcome = search_evaluations(cfg, requests[label], gravity, seed)
    # the best grip held from its own start; a search this small need not find one that also
    # holds at a hand's placement noise (its measured force may be 0: outcome.success False)
    assert ok and outcome.best_result.ok, outcome.message
    grips = ok + [outcome.best_result]
    certificates = [simcore.with_static_force(r, cfg) for r in grips]
    failures = [(k, r.max_force, v) for k, (r, c) in enumerate(zip(grips, certificates))
                for v in bars.violations(c)]
    worst = {f: max(getattr(c, f) for c in certificates) for f in FIELDS}
    summary = ", ".join(f"{f} {v:.4g}" + (f" ({math.degrees(v):.2f} deg)" if f == "joint_off_axis" else "")
                        for f, v in worst.items())
    assert not failures, (f"{label}: {len(failures)} violations in {len(grips)} grips "
                          f"(best F_max {outcome.max_force:.1f} N); worst: {summary}; "
                          f"first: {failures[:5]}")
    # the LP solved for every grip (NaN = solver failure); inf no longer occurs: every contact's
    # normal force is bounded (certificate.yaml max_contact_normal_force)
    assert not np.isnan([c.static_force for c in certificates]).any()
