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
