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
    def add_joint(f, data):
        if f == "joints.yaml":
            data["joints"]["index_xyz"] = {"lower": 0, "upper": 1, "max_torque": 1}

    with pytest.raises(ValueError, match="index_xyz"):
        simcore.load_config(_config_copy(cfg, tmp_path, add_joint))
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


def _config_copy(cfg, tmp_path, edit):
    """config/*.yaml copied to tmp_path with `edit(name, data)` applied to each file's content."""
    import yaml

    for f in ("hand_model.yaml", "joints.yaml", "simulation.yaml", "handles.yaml"):
        data = yaml.safe_load((cfg.directory / f).read_text())
        edit(f, data)
        (tmp_path / f).write_text(yaml.safe_dump(data))
    return tmp_path


@pytest.mark.parametrize("missing", ["release_steps", "finger_kp", "max_contacts_per_step"])
def test_missing_setting_raises_naming_it(cfg, tmp_path, missing):
    # config/simulation.yaml is the only source of every setting: the C++ type has no defaults
    d = _config_copy(cfg, tmp_path, lambda f, data: data.pop(missing) if f == "simulation.yaml" else None)
    with pytest.raises(ValueError, match=missing):
        simcore.load_config(d)


def test_missing_strength_raises(cfg, tmp_path):
    d = _config_copy(cfg, tmp_path, lambda f, data: data.pop("strength") if f == "joints.yaml" else None)
    with pytest.raises(ValueError, match="strength"):
        simcore.load_config(d)


def test_every_setting_is_in_simulation_yaml(cfg):
    assert set(simcore._simcore.SETTING_NAMES) == set(cfg.simulation)


@pytest.mark.parametrize("overrides,field", [
    ({"quickstep_iterations": 9}, "quickstep_iterations"),   # determinism invariant
    ({"quickstep_iterations": 0}, "quickstep_iterations"),
    ({"stage1_exact_lcp": 2}, "stage1_exact_lcp"),          # a switch
    ({"seat_contacts": -1}, "seat_contacts"),
    ({"max_contacts_per_pair": 17}, "max_contacts_per_pair"),  # the collision buffer
    ({"max_contacts_per_step": 0}, "max_contacts_per_step"),
    ({"erp": 1.0}, "erp"),
    ({"cfm": 0.0}, "cfm"),
    ({"release_steps": 0}, "release_steps"),
    ({"release_steps": 2.5}, "release_steps"),
    ({"settle_jumps": -1}, "settle_jumps"),
    ({"stage1_settle_check_steps": 0}, "stage1_settle_check_steps"),
    ({"stage1_settle_check_steps": 25}, "stage1_settle_check_steps"),  # 60-step window: whole checks only
    ({"fast_load_prediction": 2}, "fast_load_prediction"),  # a switch
    ({"fast_prediction_fraction": 0.0}, "fast_prediction_fraction"),  # a level must move
    ({"fast_prediction_fraction": 1.5}, "fast_prediction_fraction"),  # never past the predicted limit
    ({"fast_rel_tolerance": 0.0}, "fast_rel_tolerance"),  # the bracket would never close
    ({"coulomb_max_correction": 1.0}, "coulomb_max_correction"),  # friction would never come down
    ({"fast_past_predicted_limit": 0.0}, "fast_past_predicted_limit"),  # the level must lie past the limit
    ({"fast_past_predicted_limit": 1.5}, "fast_past_predicted_limit"),  # ... within the tolerance
    ({"fast_predicted_half_width": 0.0}, "fast_predicted_half_width"),
    ({"fast_predicted_half_width": 0.5}, "fast_predicted_half_width"),  # two levels no longer close the bracket
    ({"fast_bracket_margin": 0.0}, "fast_bracket_margin"),  # a level on an end does not shrink the bracket
    ({"fast_bracket_margin": 0.5}, "fast_bracket_margin"),
])
def test_unusable_setting_raises_naming_it(overrides, field):
    with pytest.raises(ValueError, match=field):
        simcore.load_config(overrides=overrides)


@pytest.mark.parametrize("setting,value,label", [
    ("coulomb_max_correction", 2.0, "incut_20/pitch0/pull_down/tilt0"),
    ("fast_past_predicted_limit", 1.0, "jug/pitch0/pull_down/tilt20"),
    ("fast_predicted_half_width", 0.25, "jug/pitch0/pull_down/tilt20"),
    ("fast_bracket_margin", 0.3, "jug/pitch0/pull_down/tilt20"),
])
def test_search_tuning_changes_the_path_not_the_answer(cfg, setting, value, label):
    # the tuning reaches the simulation (another path: steps, solves or the last digits of F_max) and
    # the answer stays within the search's bracket tolerance of the default's
    req = dict(simcore.benchmark_requests(cfg))[label]
    a = simcore.evaluate(req, cfg)
    b = simcore.evaluate(req, simcore.load_config(overrides={setting: value}))
    assert a.status == b.status == 0
    assert (a.steps, a.stage2_solves, a.max_force) != (b.steps, b.stage2_solves, b.max_force)
    assert abs(a.max_force - b.max_force) <= cfg.settings.fast_rel_tolerance * max(a.max_force, b.max_force)


def test_unset_settings_are_rejected_by_the_simulation(cfg):
    # the C++ API called without the loader: value-initialised settings cannot run
    req = simcore._api._to_input(simcore.reference_request(cfg), cfg)
    with pytest.raises(ValueError, match="time_step"):
        simcore._simcore.evaluate(cfg.model, simcore._simcore.SimSettings(), req)


def test_contacts_over_the_step_cap_make_the_evaluation_unstable():
    # a dropped contact is never silent: the reference grip has a few contacts per step
    cfg = simcore.load_config(overrides={"max_contacts_per_step": 2})
    r = simcore.evaluate(simcore.reference_request(cfg), cfg)
    assert r.status_name == "UNSTABLE" and "max_contacts_per_step" in r.status_message, r.status_message


@pytest.mark.parametrize("direction", [(1e-10, 0.0, 0.0), (0.0, 5e-324, 0.0)])
def test_too_short_force_direction_raises(cfg, direction):
    # the same bound as the node's (simcore.DIRECTION_NORM_MIN): all zero means -y_palm, a vector
    # this short means nothing
    req = simcore.reference_request(cfg, force_direction=direction)
    with pytest.raises(ValueError, match="force_direction"):
        simcore.evaluate(req, cfg)


def test_huge_force_direction_is_normalised(cfg):
    # components near the largest float: the norm overflows, the direction does not
    a = simcore.evaluate(simcore.reference_request(cfg, force_direction=(0.0, -1e308, -1e308)), cfg)
    b = simcore.evaluate(simcore.reference_request(cfg, force_direction=(0.0, -1.0, -1.0)), cfg)
    assert a.force_direction == pytest.approx(b.force_direction) and a.max_force == b.max_force
