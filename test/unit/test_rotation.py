"""simcore.rotation against scipy's Rotation: every function within 1e-12 on the benchmark inputs
(and on random ones); the written-out ones stay because scipy is not bit-identical to them."""
import math

import numpy as np
import pytest
import simcore
from scipy.spatial.transform import Rotation

from simcore import rotation as r

TOL = 1e-12


@pytest.fixture(scope="module")
def orientations():
    cfg = simcore.load_config()
    qs = [np.asarray(req.hand_orientation, float) for _, req in simcore.benchmark_requests(cfg)]
    rng = np.random.default_rng(25)
    qs += [q / np.linalg.norm(q) for q in rng.normal(size=(200, 4))]
    return qs


def test_quaternion_functions_agree_with_scipy(orientations):
    for a, b in zip(orientations, orientations[1:]):
        ra = Rotation.from_quat(a)
        np.testing.assert_allclose(r.multiply(a, b), (ra * Rotation.from_quat(b)).as_quat(),
                                   atol=TOL)
        np.testing.assert_allclose(r.matrix(a), ra.as_matrix(), atol=TOL)
        np.testing.assert_allclose(r.rotate(a, [0.0, -1.0, 0.0]), ra.apply([0.0, -1.0, 0.0]),
                                   atol=TOL)
        np.testing.assert_allclose(r.from_matrix(ra.as_matrix()), ra.as_quat(canonical=True),
                                   atol=TOL)
        np.testing.assert_allclose(r.conjugate(a), ra.inv().as_quat(), atol=TOL)


def test_axis_angle_functions_agree_with_scipy():
    rng = np.random.default_rng(7)
    for _ in range(200):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = float(rng.uniform(-math.pi, math.pi))
        expected = Rotation.from_rotvec(axis * angle)
        np.testing.assert_allclose(r.about_axis(axis, angle), expected.as_quat(), atol=TOL)
        np.testing.assert_allclose(r.axis_matrix(axis, angle), expected.as_matrix(), atol=TOL)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        np.testing.assert_allclose(r.rotate(r.z_to(d), [0.0, 0.0, 1.0]), d, atol=TOL)
        roll, pitch, yaw = r.rpy(expected.as_matrix())
        np.testing.assert_allclose(Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix(),
                                   expected.as_matrix(), atol=TOL)
