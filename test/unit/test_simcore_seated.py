"""The seated fixed grip (config/seated_model.yaml; issue 10, bar 7): F_max as a property of the model
(k, d, mu, the limits), not of the time step or of a start moved by micrometres. Three settings of
simulation.yaml: stage 1 on the exact LCP, speculative contacts, every pressing contact seated at the
merge, unloaded, with elastic friction. Opt-in: it loses the grips that hold by squeezing
(simcore/README.md)."""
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
    assert changed == {"stage1_exact_lcp", "speculative_margin", "seat_contacts"}
    assert seated.strength == cfg.strength


def test_seated_fmax_does_not_depend_on_the_time_step_on_any_benchmark_input(seated, requests):
    """h and h/2 with Eq. 1's k and d and every duration kept: within 3 % on all 20 inputs (the
    default model: 18 of 20 over 3 %, worst 49 %)."""
    fine = simcore.time_step_variant(seated, 2.0)
    with ThreadPoolExecutor(max_workers=2) as pool:
        pairs = list(pool.map(lambda q: (simcore.evaluate(q, seated), simcore.evaluate(q, fine)),
                              requests.values()))
    for label, (coarse, finer) in zip(requests, pairs):
        assert coarse.ok and finer.ok, (label, coarse.status_message, finer.status_message)
        assert abs(coarse.max_force - finer.max_force) <= 0.03 * max(coarse.max_force, finer.max_force), label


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
    """Torque-limited grip: twice the joint limits hold about twice the force (a first seated
    version, a common depth back-off, pushed the weaker fingertips through the handle and F_max
    fell from 78 to 67 N when the strength doubled)."""
    base = simcore.evaluate(simcore.reference_request(seated), seated)
    strong = simcore.evaluate(simcore.reference_request(seated, strength=2.0 * cfg.strength), seated)
    assert base.ok and strong.ok, (base.status_message, strong.status_message)
    assert base.limit_reason == strong.limit_reason == "joint torque limit exceeded"
    assert 1.8 <= strong.max_force / base.max_force <= 2.2


def test_seated_results_pass_the_certificate_and_stage1_keeps_its_joints(seated, requests):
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
    for label, req in simcore.benchmark_requests(cfg):
        if simcore.evaluate(req, cfg).ok:
            result = simcore.evaluate(req, seated)
            assert result.ok, (label, result.status_message)


def test_seated_grip_starts_unloaded_and_agrees_with_the_ramp_with_gravity(seated, requests):
    """Unloaded at the merge, the fixed grip takes the load on its seated springs only: the fast
    search and the 0.1 N ramp agree within 3 % with gravity too (the default model: 17.7 % apart on
    incut_20 pull down)."""
    label = "incut_20/pitch0/pull_down/tilt0"
    fast = simcore.evaluate(simcore.EvaluationRequest(**{**requests[label].__dict__, "gravity": True}), seated)
    ramp = simcore.evaluate(simcore.EvaluationRequest(**{**requests[label].__dict__, "gravity": True,
                                                       "stage2": "ramp"}), seated)
    assert fast.ok and ramp.ok
    assert abs(fast.max_force - ramp.max_force) <= 0.03 * max(fast.max_force, ramp.max_force)
