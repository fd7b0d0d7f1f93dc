"""Fixtures shared by the unit tests: the default simcore config and the reference evaluation."""
import pytest

import simcore


@pytest.fixture(scope="session")
def cfg():
    return simcore.load_config()


@pytest.fixture(scope="session")
def reference_evaluation(cfg):
    """(request, result) of simcore.reference_request(); copy the result before changing it."""
    request = simcore.reference_request(cfg)
    return request, simcore.evaluate(request, cfg)
