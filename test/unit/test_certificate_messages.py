"""The physics certificate in GripEvaluation (issue 10): evaluation_msg fills the certificate fields
(F_static included: a message is a published grip) and the internal contacts; results without a
certificate (failures, atlas rows) give NaN; the marker label and the render title show F_static."""
import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

import simcore
from hand_grip_node.ros import messages
from hand_grip_node.ros.markers import MarkerSettings, grip_markers
from hand_grip_node.ros.node import load_defaults
from hand_grip_node.core.text import force_label


@pytest.fixture(scope="module")
def evaluated(reference_evaluation):
    return reference_evaluation


def handle_msg(cfg):
    return messages.handle_msg("jug", {"jug": cfg.handle_geometry("jug")})


def test_evaluation_msg_carries_the_certificate_with_static_force(cfg, evaluated):
    request, result = evaluated
    result = dataclasses.replace(result)          # with_static_force stores into the result
    msg = messages.evaluation_msg(request, result, 1, 0, handle_msg(cfg), config=cfg)
    c = result.certificate
    assert c.static_status == "optimal" and msg.static_force == c.static_force > result.max_force
    for name in messages.CERTIFICATE_FIELDS:
        assert getattr(msg, name) == getattr(c, name), name
    assert msg.static_ratio == pytest.approx(msg.max_force / msg.static_force)
    assert [m.other for m in msg.contacts] == [x.other for x in result.contacts]
    assert list(msg.internal_contacts) == []
    lean = messages.evaluation_msg(request, dataclasses.replace(result, certificate=simcore.certify(
        result, cfg, static=False)), 2, 0, handle_msg(cfg), config=cfg, static_force=False)
    assert math.isnan(lean.static_force) and lean.torque_ratio == c.torque_ratio


def test_internal_contacts_in_the_message(cfg, evaluated):
    request, result = evaluated
    p = result.body_poses["index_3"][0]
    loaded = dataclasses.replace(result, certificate=None)
    loaded.internal_loads = [SimpleNamespace(body1="thumb_3", body2="index_2", position=p,
                                             normal=np.array([0.0, 1.0, 0.0]),
                                             force=np.array([0.5, 2.0, 0.0]))]
    msg = messages.evaluation_msg(request, loaded, 3, 0, handle_msg(cfg), config=cfg)
    (ic,) = msg.internal_contacts
    assert (ic.body, ic.other, ic.fingertip) == ("thumb_3", "index_2", True)
    assert (ic.force.x, ic.force.y, ic.force.z) == (0.5, 2.0, 0.0)
    assert (ic.position.x, ic.position.y, ic.position.z) == tuple(p)


def test_results_without_a_certificate_give_nan(cfg, evaluated):
    request, result = evaluated
    failed = dataclasses.replace(result, status=1, status_name="NO_HANDLE_CONTACT", max_force=0.0,
                                 certificate=None)
    atlas_row = SimpleNamespace(status=0, status_message="", status_name="", max_force=10.0,
                                palm_position=(0, 0, 0), finger_angles=[0.0] * 16, contacts=[],
                                fingertips_in_contact=0, steps=1, cpu_time=0.0)
    for r in (failed, atlas_row):
        msg = messages.evaluation_msg(request, r, 4, 0, handle_msg(cfg), config=cfg)
        assert all(math.isnan(getattr(msg, name)) for name in messages.CERTIFICATE_FIELDS)
    rejected = messages.rejected_evaluation("bad", 5, 0)
    assert all(math.isnan(getattr(rejected, name)) for name in messages.CERTIFICATE_FIELDS)


def test_marker_label_and_force_label(cfg, evaluated):
    request, result = evaluated
    result = dataclasses.replace(result)
    simcore.with_static_force(result, cfg)
    array = grip_markers(result, simcore.hand_description(cfg), cfg.handle_geometry("jug"), 0,
                         MarkerSettings.from_parameters(load_defaults().__getitem__))
    (label,) = [m for m in array.markers if m.ns == "label"]
    assert label.text == force_label(result.max_force, result.certificate.static_force)
    assert f"F_static {result.certificate.static_force:.1f} N" in label.text
    assert force_label(10.0, 40.0) == "F_max 10.0 N, F_static 40.0 N (F_max/F_static 0.25)"
    assert force_label(10.0, math.nan) == "F_max 10.0 N"
    assert "unbounded" in force_label(10.0, math.inf) and "hold no pull" in force_label(10.0, 0.0)
