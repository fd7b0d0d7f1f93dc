"""simcore: bad inputs raise ValueError naming the field; exploding settings give UNSTABLE, no crash."""
import math

import pytest

import simcore


@pytest.fixture(scope="module")
def cfg():
    return simcore.load_config()


@pytest.mark.parametrize("field,value", [
    ("hand_orientation", (0.0, 0.0, 0.0, 0.0)),
    ("hand_orientation", (0.0, 0.0, 0.0, 1.5)),
    ("hand_orientation", (0.0, 0.0, 1.0)),
    ("hand_orientation", (math.nan, 0.0, 0.0, 1.0)),
    ("force_direction", (0.0, math.inf, 0.0)),
    ("force_direction", (0.0, 1.0)),
    ("palm_position_init", (0.0, 0.0)),
    ("palm_position_init", (0.0, math.nan, 0.0)),
    ("finger_angles_target", [0.0] * 15),
    ("finger_angles_target", [0.0] * 15 + [math.nan]),
    ("handle", "no_such_preset"),
    ("handle", {"width": 0.2, "height": -0.03, "depth": 0.03}),
    ("handle", {"width": 0.2, "height": 0.03}),
    ("handle", {"width": 0.2, "height": 0.03, "depth": 0.03, "colour": 1}),
    ("strength", 0.0),
    ("strength", math.nan),
    ("stage2", "bisect"),
    ("trajectory_every", -1),
])
def test_bad_input_raises_value_error_naming_field(cfg, field, value):
    req = simcore.reference_request(cfg)
    setattr(req, field, value)
    with pytest.raises(ValueError, match=field):
        simcore.evaluate(req, cfg)


def test_quaternion_within_tolerance_is_normalised(cfg):
    req = simcore.reference_request(cfg)
    req.hand_orientation = tuple(x * (1.0 + 0.5 * simcore._api.QUATERNION_TOLERANCE) for x in req.hand_orientation)
    r = simcore.evaluate(req, cfg)
    assert r.status == 0


def test_zero_force_direction_means_minus_y_palm(cfg):
    req = simcore.reference_request(cfg, force_direction=(0.0, 0.0, 0.0))
    r = simcore.evaluate(req, cfg)
    # reference palm: y_palm = +y_wall, so "along the palm, pulling" is -y_wall
    assert r.force_direction == pytest.approx([0.0, -1.0, 0.0])


def test_unknown_joint_or_setting_in_config_raises(cfg, tmp_path):
    import shutil

    import yaml

    for f in ("hand_model.yaml", "joints.yaml", "simulation.yaml", "handles.yaml"):
        shutil.copy(cfg.directory / f, tmp_path / f)
    joints = yaml.safe_load((tmp_path / "joints.yaml").read_text())
    joints["joints"]["index_xyz"] = {"lower": 0, "upper": 1, "max_torque": 1}
    (tmp_path / "joints.yaml").write_text(yaml.safe_dump(joints))
    with pytest.raises(ValueError, match="index_xyz"):
        simcore.load_config(tmp_path)
    with pytest.raises(ValueError, match="no_such_setting"):
        simcore.load_config(overrides={"no_such_setting": 1.0})


def test_hold_rejects_bad_force(cfg):
    with pytest.raises(ValueError, match="force"):
        simcore.hold(simcore.reference_request(cfg), cfg, -1.0)


@pytest.mark.parametrize("overrides", [
    {"palm_kp": 1.0e9, "palm_max_force": 1.0e12},  # explicit holding force far beyond m/h^2
    {"time_step": 0.2, "palm_kp": 2.0e6},    # huge time step
])
def test_exploding_configuration_is_unstable_not_a_crash(overrides):
    cfg = simcore.load_config(overrides=overrides)
    req = simcore.reference_request(cfg)
    req.palm_position_init = (0.0, 0.0, 0.2)  # away from the handle: the controller must act
    r = simcore.evaluate(req, cfg)
    assert r.status == 2 and r.status_name == "UNSTABLE", (r.status_name, r.status_message)
    assert r.max_force == 0.0
    assert r.progress < 1.0


def test_missing_handle_gives_no_contact(cfg):
    req = simcore.reference_request(cfg)
    req.palm_position_init = (0.0, 0.5, 0.3)
    r = simcore.evaluate(req, cfg)
    assert r.status == 1 and r.status_name == "NO_HANDLE_CONTACT"
    assert r.max_force == 0.0 and 0.0 <= r.progress < 0.5 + 1e-9


def test_ode_errors_are_exceptions_not_aborts():
    msg = simcore._simcore.ode_error_selftest()
    assert "dMassCheck" in msg  # ODE's assertion reached our handler; the process is still alive


def test_negative_inertia_in_config_raises(cfg):
    hand = dict(cfg.hand_model)
    hand["phalanxes"] = {k: dict(v) for k, v in cfg.hand_model["phalanxes"].items()}
    hand["phalanxes"]["index_2"]["I_r"] = -1e-6
    with pytest.raises(ValueError, match="index_2"):
        simcore._api._build_model(hand, cfg.joints)
