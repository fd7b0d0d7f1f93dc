"""The seated fixed grip (config/seated_model.yaml; issue 10, bar 7): stage 1 on the exact LCP, every
contact seated at the merge with its normal force and elastic friction. What it is for: F_max
that does not depend on the time step or on a start moved by micrometres, and that still obeys the
physics the default model obeys (certificate, strength scaling, determinism)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import yaml

import simcore

# benchmark inputs where the default model's F_max moves most with the step (h vs h/2: 23 %, 8 %, 9 %)
TIMESTEP_INPUTS = ("big_jug/pitch0/pull_down/tilt0", "jug/pitch10/pull_down/tilt0", "sloper_20/pitch0/pull_up/tilt20")
MOVE_M = 1e-5   # a start moved by 10 um, far below anything a hand placement could tell apart


@pytest.fixture(scope="module")
def seated(cfg):
    return simcore.seated_model(cfg)


@pytest.fixture(scope="module")
def requests(cfg):
    return dict(simcore.benchmark_requests(cfg))


def test_seated_model_is_the_default_with_its_three_settings(cfg, seated):
    changed = {k for k in cfg.simulation if cfg.simulation[k] != seated.simulation[k]}
    assert changed == {"stage1_exact_lcp", "seat_contacts"}
    assert seated.strength == cfg.strength


@pytest.mark.parametrize("label", TIMESTEP_INPUTS)
def test_seated_fmax_does_not_depend_on_the_time_step(seated, requests, label):
    coarse = simcore.evaluate(requests[label], seated)
    fine = simcore.evaluate(requests[label], simcore.time_step_variant(seated, 2.0))
    assert coarse.ok and fine.ok, (coarse.status_message, fine.status_message)
    assert abs(coarse.max_force - fine.max_force) <= 0.03 * max(coarse.max_force, fine.max_force)


@pytest.mark.parametrize("label", TIMESTEP_INPUTS[:2])
@pytest.mark.parametrize("axis", [1, 2])
def test_seated_fmax_does_not_jump_when_the_start_moves_by_micrometres(seated, requests, label, axis):
    req = requests[label]
    moved = list(req.palm_position_init)
    moved[axis] += MOVE_M
    a = simcore.evaluate(req, seated)
    b = simcore.evaluate(simcore.EvaluationRequest(**{**req.__dict__, "palm_position_init": moved}), seated)
    assert a.ok and b.ok
    assert abs(a.max_force - b.max_force) <= 0.02 * a.max_force


def test_seated_fmax_scales_with_strength(cfg, seated):
    """Torque-limited grip: twice the joint limits hold about twice the force (the first seated
    version, a common depth back-off, pushed the weaker fingertips through the handle and F_max
    fell from 78 to 67 N when the strength doubled)."""
    base = simcore.evaluate(simcore.reference_request(seated), seated)
    strong = simcore.evaluate(simcore.reference_request(seated, strength=2.0 * cfg.strength), seated)
    assert base.ok and strong.ok, (base.status_message, strong.status_message)
    assert base.limit_reason == strong.limit_reason == "joint torque limit exceeded"
    assert 1.8 <= strong.max_force / base.max_force <= 2.2


def test_seated_results_pass_the_certificate(seated, requests):
    bars = simcore.certificate.settings(seated).acceptance
    for label in TIMESTEP_INPUTS:
        r = simcore.evaluate(requests[label], seated)
        c = simcore.with_static_force(r, seated)
        assert not bars.violations(c), (label, bars.violations(c))
        # the exact LCP keeps the multibody on its joints to round-off already before the projection
        assert r.stage1_joint_separation < 1e-5 and r.stage1_joint_off_axis < 1e-4


def test_seated_threaded_equals_serial_bit_for_bit(seated, requests):
    reqs = [requests[label] for label in TIMESTEP_INPUTS]
    serial = [simcore.evaluate(q, seated) for q in reqs]
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = list(pool.map(lambda q: simcore.evaluate(q, seated), reversed(reqs)))[::-1]
    for a, b in zip(serial, threaded):
        assert a.max_force == b.max_force and a.steps == b.steps
        assert np.array_equal(a.joint_torques, b.joint_torques)


def test_seated_model_file_with_an_unknown_setting_is_refused(cfg, tmp_path):
    for f in cfg.directory.glob("*.yaml"):
        (tmp_path / f.name).write_text(f.read_text())
    (tmp_path / simcore.SEATED_MODEL_FILE).write_text(yaml.safe_dump({"seat_contacts": 1, "seat_depth": 0.001}))
    with pytest.raises(ValueError, match="seat_depth"):
        simcore.seated_model(simcore.load_config(tmp_path))


def test_seated_model_holds_every_benchmark_grip_the_default_holds(cfg, seated):
    """The merge starts the seated hand at rest, balanced by the holding force: with stage 1's own
    holding force and velocity, sloper_20 pull down tilted 20 deg slid off at the release."""
    for label, req in simcore.benchmark_requests(cfg):
        default, seated_result = simcore.evaluate(req, cfg), simcore.evaluate(req, seated)
        if default.ok:
            assert seated_result.ok, (label, seated_result.status_message)
