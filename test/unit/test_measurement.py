"""F_max as a measurement (hand_grip_node.search.measurement): the quantile over jittered starts,
its order-statistic interval, the grip-quality rules as constraints, draws of their own."""
import math

import numpy as np
import pytest
from scipy.stats import binom

import simcore
from hand_grip_node.search.measurement import (MeasurementSettings, contains, jittered_requests, measure,
                                               qualifying_force, quantile_interval, summarise)


@pytest.fixture(scope="module")
def settings():
    return MeasurementSettings.from_config()


def test_interval_of_the_median_of_15_is_the_textbook_one():
    # 1-based order statistics 4..12 of 15 cover the median with 96.5 %; 5..11 only with 88.2 %
    assert quantile_interval(15, 0.5, 0.9) == (3, 11)
    assert quantile_interval(15, 0.5, 0.85) == (4, 10)
    for n, q, c in ((15, 0.5, 0.9), (31, 0.25, 0.95), (8, 0.5, 0.9)):
        j, k = quantile_interval(n, q, c)
        assert binom.cdf(k, n, q) - binom.cdf(j, n, q) >= c or (j, k) == (0, n - 1)
    assert quantile_interval(3, 0.5, 0.99) == (0, 2)       # too few draws: the whole range


def test_draws_are_their_own_and_fixed(cfg, settings):
    req = simcore.reference_request(cfg)
    a, b = jittered_requests(req, settings, simcore), jittered_requests(req, settings, simcore)
    assert len(a) == settings.draws
    assert [r.palm_position_init for r in a] == [r.palm_position_init for r in b]
    moved = np.array([r.palm_position_init for r in a]) - np.asarray(req.palm_position_init)
    # the palm noise has the configured scale (15 x 3 normal draws: within a factor 2)
    assert 0.5 * settings.palm_m < moved.std() < 2.0 * settings.palm_m
    other = jittered_requests(req, MeasurementSettings(**{**vars(settings), "seed": settings.seed + 1}), simcore)
    assert [r.palm_position_init for r in other] != [r.palm_position_init for r in a]


def test_the_reference_grip_measures_close_to_its_single_simulation(cfg, settings, reference_evaluation):
    """The reference jug is no cliff edge: at a hand's placement noise the median stays within
    10 % of the one simulation from the exact start, inside its own interval's range."""
    req, res = reference_evaluation
    m = measure(req, settings, config=cfg)
    assert m.draws == settings.draws and m.qualifying >= settings.draws // 2 + 1
    assert abs(m.value - res.max_force) <= 0.1 * res.max_force, (m.value, res.max_force)
    assert m.lower <= m.value <= m.upper and contains(m, m.value)


def test_a_draw_that_breaks_a_grip_rule_counts_as_zero(cfg, settings, reference_evaluation):
    req, res = reference_evaluation
    assert qualifying_force(req, res, settings) == res.max_force
    strict = MeasurementSettings(**{**vars(settings), "min_fingertips": res.fingertips_in_contact + 1})
    assert qualifying_force(req, res, strict) == 0.0
    short = MeasurementSettings(**{**vars(settings), "max_palm_travel_m": 1e-9})
    assert qualifying_force(req, res, short) == 0.0
    failed = simcore.evaluate(simcore.reference_request(cfg, palm_position_init=(0.0, 0.3, 0.3)), cfg)
    assert not failed.ok and qualifying_force(req, failed, settings) == 0.0


def test_a_grip_that_holds_in_fewer_than_half_of_the_draws_measures_zero(settings):
    forces = [0.0] * 8 + [100.0] * 7
    m = summarise(forces, settings)
    assert m.value == 0.0 and m.qualifying == 7 and m.lower == 0.0 and m.upper == 100.0


@pytest.mark.parametrize("field,bad", [("draws", 0), ("quantile", 1.0), ("confidence", 0.0),
                                       ("palm_m", -1e-3), ("min_fingertips", 6), ("max_palm_travel_m", 0.0),
                                       ("workers", 0), ("angle_rad", math.nan)])
def test_bad_settings_are_refused_naming_the_field(field, bad):
    with pytest.raises(ValueError, match=f"measurement.{field}"):
        MeasurementSettings.from_config(**{field: bad})
