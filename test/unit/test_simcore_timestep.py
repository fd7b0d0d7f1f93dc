"""Issue 10, bar 7: F_max is a property of the model (k, d, mu, the limits), not of the time step or of
a start moved by micrometres. The default model gets there with the seated fixed grip (every pressing
contact seated at the merge, unloaded, with elastic friction) at h = 0.5 ms; config/overlap_grip.yaml
sets the fixed grip back to the geoms' overlap, the model before it (simcore/README.md)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import yaml

import simcore

# benchmark inputs where the overlap grip's F_max moved most with the step at 1 ms (23 %, 8 %, 9 %)
TIMESTEP_INPUTS = ("big_jug/pitch0/pull_down/tilt0", "jug/pitch10/pull_down/tilt0", "sloper_20/pitch0/pull_up/tilt20")
MOVE_M = 1e-5   # a start moved by 10 um, far below anything a hand placement could tell apart


@pytest.fixture(scope="module")
def requests(cfg):
    return dict(simcore.benchmark_requests(cfg))


def test_overlap_grip_differs_from_the_default_in_its_fixed_grip_only(cfg):
    overlap = simcore.overlap_grip_model(cfg)
    changed = {k for k in cfg.simulation if cfg.simulation[k] != overlap.simulation[k]}
    assert changed == {"seat_contacts"}
    assert overlap.strength == cfg.strength


def test_fmax_does_not_depend_on_the_time_step_on_any_benchmark_input(cfg, requests):
    """h and h/2 with Eq. 1's k and d and every duration kept: within 3 % on all 20 inputs (the
    overlap grip at the paper's 1 ms: 18 of 20 over 3 %, worst 49 %)."""
    fine = simcore.time_step_variant(cfg, 2.0)
    with ThreadPoolExecutor(max_workers=2) as pool:
        pairs = list(pool.map(lambda q: (simcore.evaluate(q, cfg), simcore.evaluate(q, fine)), requests.values()))
    for label, (coarse, finer) in zip(requests, pairs):
        assert coarse.ok and finer.ok, (label, coarse.status_message, finer.status_message)
        assert abs(coarse.max_force - finer.max_force) <= 0.03 * max(coarse.max_force, finer.max_force), label


@pytest.mark.parametrize("label", TIMESTEP_INPUTS[:2])
@pytest.mark.parametrize("axis", [1, 2])
def test_fmax_does_not_jump_when_the_start_moves_by_micrometres(cfg, requests, label, axis):
    req = requests[label]
    moved = list(req.palm_position_init)
    moved[axis] += MOVE_M
    a = simcore.evaluate(req, cfg)
    b = simcore.evaluate(simcore.EvaluationRequest(**{**req.__dict__, "palm_position_init": moved}), cfg)
    assert a.ok and b.ok
    assert abs(a.max_force - b.max_force) <= 0.02 * a.max_force


def test_fmax_scales_with_strength(cfg):
    """Torque-limited grip: twice the joint limits hold about twice the force (a first seated
    version, a common depth back-off, pushed the weaker fingertips through the handle and F_max
    fell from 78 to 67 N when the strength doubled)."""
    base = simcore.evaluate(simcore.reference_request(cfg), cfg)
    strong = simcore.evaluate(simcore.reference_request(cfg, strength=2.0 * cfg.strength), cfg)
    assert base.ok and strong.ok, (base.status_message, strong.status_message)
    assert base.limit_reason == strong.limit_reason == "joint torque limit exceeded"
    assert 1.8 <= strong.max_force / base.max_force <= 2.2


def test_results_pass_the_certificate(cfg, requests):
    bars = simcore.certificate.settings(cfg).acceptance
    for label in TIMESTEP_INPUTS:
        r = simcore.evaluate(requests[label], cfg)
        c = simcore.with_static_force(r, cfg)
        assert not bars.violations(c), (label, bars.violations(c))


def test_threaded_equals_serial_bit_for_bit(cfg, requests):
    reqs = [requests[label] for label in TIMESTEP_INPUTS]
    serial = [simcore.evaluate(q, cfg) for q in reqs]
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = list(pool.map(lambda q: simcore.evaluate(q, cfg), reversed(reqs)))[::-1]
    for a, b in zip(serial, threaded):
        assert a.max_force == b.max_force and a.steps == b.steps
        assert np.array_equal(a.joint_torques, b.joint_torques)


def test_overlap_grip_file_with_an_unknown_setting_is_refused(cfg, tmp_path):
    for f in cfg.directory.glob("*.yaml"):
        (tmp_path / f.name).write_text(f.read_text())
    (tmp_path / simcore.OVERLAP_GRIP_FILE).write_text(yaml.safe_dump({"seat_contacts": False, "seat_depth": 0.001}))
    with pytest.raises(ValueError, match="seat_depth"):
        simcore.overlap_grip_model(simcore.load_config(tmp_path))


def test_default_holds_every_benchmark_grip_the_overlap_grip_holds(cfg):
    overlap = simcore.overlap_grip_model(cfg)
    for label, req in simcore.benchmark_requests(cfg):
        if simcore.evaluate(req, overlap).ok:
            result = simcore.evaluate(req, cfg)
            assert result.ok, (label, result.status_message)


def test_seated_grip_agrees_with_the_ramp_with_gravity(cfg, requests):
    """Unloaded at the merge, the fixed grip takes the load on its seated springs only: the fast
    search and the 0.1 N ramp agree within 3 % with gravity too (the overlap grip: 17.7 % apart on
    this input)."""
    req = simcore.EvaluationRequest(**{**requests["incut_20/pitch0/pull_down/tilt0"].__dict__, "gravity": True})
    fast = simcore.evaluate(req, cfg)
    ramp = simcore.evaluate(simcore.EvaluationRequest(**{**req.__dict__, "stage2": "ramp"}), cfg)
    assert fast.ok and ramp.ok
    assert abs(fast.max_force - ramp.max_force) <= 0.03 * max(fast.max_force, ramp.max_force)


def test_exact_stage1_with_speculative_contacts_keeps_the_joints_and_the_bar(cfg, requests):
    """The stage-1 alternative measured at the paper's 1 ms (exact LCP, speculative contacts): the
    multibody stays on its joints to round-off before the projection, and F_max keeps the bar."""
    paper_step = simcore.time_step_variant(cfg, 0.5)
    exact = simcore.load_config(cfg.directory, overrides={**paper_step.simulation, "strength": cfg.strength,
                                                          "stage1_exact_lcp": True, "speculative_margin": 0.003})
    for label in TIMESTEP_INPUTS:
        a = simcore.evaluate(requests[label], exact)
        b = simcore.evaluate(requests[label], simcore.time_step_variant(exact, 2.0))
        assert a.ok and b.ok, (label, a.status_message, b.status_message)
        assert a.stage1_joint_separation < 1e-5 and a.stage1_joint_off_axis < 1e-4
        assert abs(a.max_force - b.max_force) <= 0.03 * max(a.max_force, b.max_force), label
