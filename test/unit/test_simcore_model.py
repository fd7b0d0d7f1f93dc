"""simcore model: mass properties vs the paper's Table 1, Eq. 1 contact constants, names, layout."""
import math

import numpy as np
import pytest

import simcore


@pytest.fixture(scope="module")
def cfg():
    return simcore.load_config()


def test_names_and_order(cfg):
    assert len(simcore.JOINT_NAMES) == 16
    assert simcore.JOINT_NAMES[0] == "index_mcp" and simcore.JOINT_NAMES[-1] == "thumb_ip"
    assert simcore.BODY_NAMES[0] == "palm" and len(simcore.BODY_NAMES) == 16
    desc = simcore.hand_description(cfg)
    assert [j["name"] for j in desc["joints"]] == list(simcore.JOINT_NAMES)
    assert [b["name"] for b in desc["bodies"]] == list(simcore.BODY_NAMES)
    # the thumb CMC is a universal joint: two axes, same parent and child, perpendicular
    cmc = [j for j in desc["joints"] if j["name"].startswith("thumb_cmc")]
    assert cmc[0]["parent"] == cmc[1]["parent"] == "palm" and cmc[0]["child"] == cmc[1]["child"] == "thumb_1"
    assert abs(np.dot(cmc[0]["axis"], cmc[1]["axis"])) < 1e-9


def test_phalanx_mass_and_inertia_match_table1(cfg):
    desc = simcore.hand_description(cfg)
    table = cfg.hand_model["phalanxes"]
    for body in desc["bodies"][1:]:
        ref = table[body["name"]]
        assert body["mass"] == pytest.approx(ref["m_c"], rel=0.02), body["name"]
        inertia = body["inertia"]  # body frame, capsule axis = local z
        assert inertia[2, 2] == pytest.approx(ref["I_h"], rel=0.02), body["name"] + " I_h"
        assert inertia[0, 0] == pytest.approx(ref["I_r"], rel=0.02), body["name"] + " I_r"
        assert inertia[1, 1] == pytest.approx(ref["I_r"], rel=0.02), body["name"] + " I_r"
        # cross-check of I_h against the solid capsule formula (ODE, geometry only)
        # Table 1 masses are density 1000 kg/m^3 capsules
        r, h = ref["r_c"], ref["h_c"]
        volume = math.pi * r * r * h + 4.0 / 3.0 * math.pi * r ** 3
        assert 1000.0 * volume == pytest.approx(ref["m_c"], rel=0.02), body["name"] + " density"


def test_table1_long_axis_inertia_is_a_solid_capsule():
    """I_h of Table 1 is the solid-capsule value (ODE geometry), an independent check of the table."""
    geo = simcore.load_config(overrides={})
    geo.hand_model["use_table1_inertia"] = False
    from simcore import _api

    model = _api._build_model(geo.hand_model, geo.joints)
    for b in model.bodies[1:]:
        mass, inertia = simcore._simcore.mass_properties(b)
        ref = geo.hand_model["phalanxes"][b.name]
        assert inertia[8] == pytest.approx(ref["I_h"], rel=0.02), b.name


def test_palm_mass_and_inertia_match_paper(cfg):
    palm = simcore.hand_description(cfg)["bodies"][0]
    assert palm["shape"] == "box"
    assert palm["size"] == pytest.approx([0.0887, 0.1046, 0.040])  # width (x), height (y), depth (z)
    assert palm["mass"] == pytest.approx(0.3714, rel=0.02)
    ref = cfg.hand_model["palm"]["inertia_reference"]
    assert palm["inertia"][1, 1] == pytest.approx(ref["height_axis"], rel=0.02)
    assert palm["inertia"][0, 0] == pytest.approx(ref["width_axis"], rel=0.02)
    assert palm["inertia"][2, 2] == pytest.approx(ref["depth_axis"], rel=0.02)


def test_total_mass_follows_table1(cfg):
    total = sum(b["mass"] for b in simcore.hand_description(cfg)["bodies"])
    assert total == pytest.approx(0.700, abs=0.005)


def test_eq1_contact_stiffness_and_damping(cfg):
    s = cfg.simulation
    k = s["erp"] / (s["time_step"] * s["cfm"])
    d = (1.0 - s["erp"]) / s["cfm"]
    # the paper's w_ERP / w_CFM at its h = 1 ms give the same k and d (Eq. 1) as simulation.yaml's at its h
    paper_h = 1e-3
    assert 9.74e-4 / (paper_h * 3.19e-4) == pytest.approx(k, rel=1e-3)
    assert (1.0 - 9.74e-4) / 3.19e-4 == pytest.approx(d, rel=1e-3)
    assert k == pytest.approx(3.05e3, rel=0.01)
    assert d == pytest.approx(3.13e3, rel=0.01)
    assert cfg.settings.erp == s["erp"] and cfg.settings.cfm == s["cfm"] and cfg.settings.mu == 1.0


def test_joint_limits_from_config(cfg):
    desc = simcore.hand_description(cfg)
    jt = cfg.joints["joints"]
    for j in desc["joints"]:
        assert j["lower"] == pytest.approx(math.radians(jt[j["name"]]["lower"]))
        assert j["upper"] == pytest.approx(math.radians(jt[j["name"]]["upper"]))
        assert j["max_torque"] == pytest.approx(jt[j["name"]]["max_torque"] * cfg.strength)
    mcp = {j["name"]: j for j in desc["joints"]}["index_mcp"]
    assert mcp["max_torque_unscaled"] == pytest.approx(1.0)  # Purves & Berme 1980


def test_phalanx_capsules_overlap_at_joints(cfg):
    """Neighbouring capsules of a finger share the joint point inside both end spheres."""
    desc = simcore.hand_description(cfg)
    bodies = {b["name"]: b for b in desc["bodies"]}
    for j in desc["joints"]:
        if j["parent"] == "palm":
            continue
        for name in (j["parent"], j["child"]):
            b = bodies[name]
            dist = np.linalg.norm(b["position"] - j["anchor"])
            assert dist == pytest.approx(b["length"] / 2, abs=1e-9)  # anchor = centre of an end sphere


def test_load_config_reads_the_folder_it_is_given(tmp_path, monkeypatch, cfg):
    """simcore finds no folder of its own: the caller names it, or $HAND_GRIP_CONFIG_DIR."""
    assert simcore.load_config(cfg.directory).directory == cfg.directory
    with pytest.raises(FileNotFoundError, match="not a config folder"):
        simcore.load_config(tmp_path)
    monkeypatch.setenv("HAND_GRIP_CONFIG_DIR", str(tmp_path))
    with pytest.raises(FileNotFoundError, match="not a config folder"):
        simcore.load_config()
    monkeypatch.delenv("HAND_GRIP_CONFIG_DIR")
    with pytest.raises(ValueError, match="name the config folder"):
        simcore.load_config()


def _mirrored_config(tmp_path, hand):
    import shutil
    folder = tmp_path / f"config_{hand}"
    shutil.copytree(simcore.load_config().directory, folder)
    path = folder / "hand_model.yaml"
    text = path.read_text()
    assert "\nhand: right\n" in text
    path.write_text(text.replace("\nhand: right\n", f"\nhand: {hand}\n"))
    return simcore.load_config(folder)


def test_right_hand_has_its_thumb_on_plus_x():
    desc = simcore.hand_description()
    assert desc["hand"] == "right"
    pos = {b["name"]: b["position"] for b in desc["bodies"]}
    assert pos["thumb_1"][0] > 0 and pos["index_1"][0] > 0 > pos["little_1"][0]


def test_left_hand_mirrors_the_right_hands_grip(tmp_path):
    """hand: left is the mirror image through the palm's y-z plane: one Algorithm-1 evaluation at
    the mirrored pose (wall frame mirrored through x = 0, the handle is symmetric) with the same
    target angles gives the right hand's F_max within 2 %."""
    right = simcore.load_config()
    left = _mirrored_config(tmp_path, "left")
    lpos = {b.name: np.array(b.position) for b in left.model.bodies}
    rpos = {b.name: np.array(b.position) for b in right.model.bodies}
    for name in rpos:
        np.testing.assert_allclose(lpos[name], rpos[name] * [-1, 1, 1], atol=1e-15)
    mirror = np.array([-1.0, 1.0, 1.0])
    for label in ("jug/pitch0/pull_down/tilt20", "incut_20/pitch0/pull_up/tilt0"):
        req = dict(simcore.benchmark_requests(right))[label]
        x, y, z, w = req.hand_orientation
        mirrored = simcore.EvaluationRequest(**{
            **req.__dict__, "hand_orientation": (x, -y, -z, w),
            "palm_position_init": tuple(np.array(req.palm_position_init) * mirror),
            "force_direction": tuple(np.array(req.force_direction) * mirror)})
        a, b = simcore.evaluate(req, right), simcore.evaluate(mirrored, left)
        assert a.ok and b.ok, (a.status_message, b.status_message)
        assert abs(a.max_force - b.max_force) <= 0.02 * a.max_force, (label, a.max_force, b.max_force)
        assert a.fingertips_in_contact == b.fingertips_in_contact


def test_unknown_hand_is_refused(tmp_path):
    with pytest.raises(ValueError, match="hand_model.hand"):
        _mirrored_config(tmp_path, "both")


def test_time_step_variant_keeps_eq1_stiffness_damping_and_durations():
    cfg = simcore.load_config()
    fine = simcore.time_step_variant(cfg, 2.0)
    s, f = cfg.settings, fine.settings
    assert f.time_step == pytest.approx(s.time_step / 2)
    k = lambda x: x.erp / (x.time_step * x.cfm)        # noqa: E731  Eq. 1 stiffness
    d = lambda x: (1 - x.erp) / x.cfm                   # noqa: E731  Eq. 1 damping
    assert k(f) == pytest.approx(k(s), rel=1e-12) and d(f) == pytest.approx(d(s), rel=1e-12)
    assert f.world_erp / f.time_step == pytest.approx(s.world_erp / s.time_step)
    for key in cfg.simulation:
        if key.endswith("_steps"):
            assert getattr(f, key) == 2 * getattr(s, key), key
    assert fine.strength == cfg.strength
    with pytest.raises(ValueError, match="factor"):
        simcore.time_step_variant(cfg, 0.0)
