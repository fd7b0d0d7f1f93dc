"""simcore: the fast stage-2 search agrees with the paper-faithful ramp on every benchmark input."""
import pytest

import simcore

_CFG = simcore.load_config()
_INPUTS = simcore.benchmark_requests(_CFG)


def test_benchmark_set_covers_pull_up_pull_down_and_handles():
    labels = [label for label, _ in _INPUTS]
    assert len(labels) >= 20
    assert any("pull_up" in x for x in labels) and any("pull_down" in x for x in labels)
    assert len({x.split("/")[0] for x in labels}) >= 4


@pytest.mark.parametrize("label,req", [pytest.param(label, req, id=label) for label, req in _INPUTS])
def test_fast_agrees_with_ramp(label, req):
    fast = simcore.evaluate(req, _CFG)
    req_ramp = simcore.EvaluationRequest(**{**req.__dict__, "stage2": "ramp"})
    ramp = simcore.evaluate(req_ramp, _CFG)
    assert fast.status == ramp.status, (fast.status_message, ramp.status_message)
    assert fast.status == 0, fast.status_message
    assert fast.max_force == pytest.approx(ramp.max_force, rel=0.03)
    # the ramp raises F in small fixed steps: it needs many more steps
    assert ramp.steps_stage2 > 5 * fast.steps_stage2


def test_load_prediction_keeps_fmax_and_shortens_stage2():
    # fast_load_prediction (simcore/README.md): on an elastic grip the levels follow the line through
    # the last two held ones and the bracket closes where the torques cross the limit; F_max stays the
    # coarse ramp's within two bracket widths, in far fewer stage-2 steps
    plain = simcore.load_config(overrides={"fast_load_prediction": False})
    tol = 2 * float(_CFG.simulation["fast_rel_tolerance"])
    on_steps, off_steps, apart = [], [], []
    for label, req in _INPUTS:
        on, off = simcore.evaluate(req, _CFG), simcore.evaluate(req, plain)
        assert on.status == off.status == 0, (label, on.status_message, off.status_message)
        on_steps.append(on.steps_stage2)
        off_steps.append(off.steps_stage2)
        if abs(on.max_force - off.max_force) > tol * off.max_force:
            apart.append((label, on.max_force, off.max_force))
    assert not apart, apart
    assert sum(on_steps) < 0.8 * sum(off_steps), (on_steps, off_steps)


def test_predicted_levels_stop_short_of_where_the_grip_stops_being_elastic():
    # at strength 4.0 the line through this grip's first held levels reaches a contact's friction
    # bound or lift-off before any torque limit; a prediction that aimed at the torque limit alone
    # jumped past it, held 1.02 x the ramp's F_max and answered 4.7 % above the ramp. Stopping there,
    # the coarse ramp walks through the change and the answer is the ramp's
    label = "sloper_20/pitch0/pull_up/tilt0"
    req = simcore.EvaluationRequest(**{**dict(_INPUTS)[label].__dict__, "strength": 4.0})
    fast = simcore.evaluate(req, _CFG)
    ramp = simcore.evaluate(simcore.EvaluationRequest(**{**req.__dict__, "stage2": "ramp"}), _CFG)
    assert fast.status == ramp.status == 0, (fast.status_message, ramp.status_message)
    assert fast.max_force == pytest.approx(ramp.max_force, rel=0.01)
    assert not simcore.hold(req, _CFG, 1.02 * ramp.max_force).held


def test_a_predicted_level_that_leaves_the_elastic_grip_is_undone():
    # a grip a seeded search evaluated (down/a0/t0): it slips at 27.5 N along the coarse ramp and at
    # 24.6 N along the 0.1 N ramp. A predicted level that was kept although the grip had changed on
    # the way held it at 122 N, and the search made that its answer; undone, the coarse ramp's
    # answer stands
    req = simcore.EvaluationRequest(
        hand_orientation=(0.0, 1.0, 0.0, 0.0), force_direction=(0.0, -1.0, 0.0),
        palm_position_init=(-0.02621506858805862, -0.10574573800757124, 0.05318318099045206),
        finger_angles_target=[0.2892240390340853, 1.7452444641589784, -0.23118146185467553, 0.2421154307135423,
                              1.745360934721345, -0.16764860826872896, 0.26016081855135736, 1.7454720232617607,
                              -0.1681547396751357, 0.27874047421314707, 1.4495357690655293, -0.08040996754615991,
                              0.6979902366893836, 0.5290303553998703, 0.959880032523991, 1.0854971797998783])
    fast = simcore.evaluate(req, _CFG)
    coarse = simcore.evaluate(req, simcore.load_config(overrides={"fast_load_prediction": False}))
    assert fast.status == coarse.status == 0, (fast.status_message, coarse.status_message)
    assert fast.max_force == pytest.approx(coarse.max_force, rel=0.01)
    assert fast.max_force < 1.5 * simcore.evaluate(simcore.EvaluationRequest(**{**req.__dict__, "stage2": "ramp"}),
                                                   _CFG).max_force
