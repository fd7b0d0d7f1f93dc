"""The physics certificate (issue 10, deliverables 3 and 4): it detects broken physics in results
made by hand (friction beyond mu n, a displaced phalanx, a torque above its limit, an unbalanced
force), it agrees with real evaluations where the simulator is known to be right (torques, force
balance, F_max <= F_static), and its pieces match ODE and simple statics."""
import ctypes
import ctypes.util
import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import simcore
from simcore import certificate as cert
from simcore.rotation import multiply, rotate


@pytest.fixture(scope="module")
def bars(cfg):
    return cert.settings(cfg).acceptance


@pytest.fixture(scope="module")
def reference(reference_evaluation):
    r = reference_evaluation[1]
    assert r.ok and len(r.contacts) >= 4
    return r


def variant(result, contacts=None, poses=None):
    """A copy of ``result`` with other contacts and/or body poses (no certificate yet)."""
    return dataclasses.replace(result, contacts=contacts if contacts is not None else list(result.contacts),
                               body_poses=poses if poses is not None else dict(result.body_poses),
                               certificate=None)


def with_force(contact, force):
    return dataclasses.replace(contact, force=np.asarray(force, dtype=float))


def axis_index(cfg, name):
    return [a.name for a in cfg.model.axes].index(name)


def rotation(axis, angle):
    """Quaternion (x, y, z, w) of a rotation by ``angle`` about unit ``axis``."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.r_[axis * math.sin(angle / 2), math.cos(angle / 2)]


def turned(result, body, quat, about):
    """Body poses with ``body`` rotated by ``quat`` about the world point ``about``."""
    poses = dict(result.body_poses)
    p, q = poses[body]
    poses[body] = (about + rotate(quat, p - about), np.array(multiply(quat, q)))
    return poses


# ------------------------------------------------------------------ (a) broken results fail

def test_friction_beyond_mu_n_is_caught_in_odes_pyramid(cfg, reference, bars):
    mu = cfg.settings.mu
    c = reference.contacts[0]
    n = float(np.dot(c.force, c.normal))
    t1, t2 = cert.plane_space(c.normal)
    broken = variant(reference, [with_force(c, n * c.normal + 1.5 * mu * n * t1)] + reference.contacts[1:])
    got = cert.certify(broken, cfg, static=False)
    assert got.friction_ratio_pyramid == pytest.approx(1.5, rel=1e-9)
    assert got.friction_ratio_cone == pytest.approx(1.5, rel=1e-9)
    assert got.worst_friction_contact == 0
    assert any(v.startswith("friction_ratio_pyramid") for v in bars.violations(got))
    # inside the pyramid (0.9 mu n per component) but outside the cone (0.9 sqrt 2 = 1.27)
    corner = variant(reference, [with_force(c, n * c.normal + 0.9 * mu * n * (t1 + t2))]
                     + reference.contacts[1:])
    got = cert.certify(corner, cfg, static=False)
    assert got.friction_ratio_pyramid == pytest.approx(0.9, rel=1e-9)
    assert got.friction_ratio_cone == pytest.approx(0.9 * math.sqrt(2), rel=1e-9)


def test_friction_on_an_unloaded_contact(cfg, reference):
    floor = cert.settings(cfg).friction_force_floor
    c = reference.contacts[0]
    t1, _ = cert.plane_space(c.normal)
    pulled = variant(reference, [with_force(c, -0.1 * c.normal + 10 * floor * t1)] + reference.contacts[1:])
    assert cert.certify(pulled, cfg, static=False).friction_ratio_pyramid == math.inf
    noise = variant(reference, [with_force(c, 0.1 * floor * t1)] + reference.contacts[1:])
    assert cert.certify(noise, cfg, static=False).friction_pyramid[0] == 0.0


def test_displaced_phalanx_separates_its_joints(cfg, reference, bars):
    poses = dict(reference.body_poses)
    p, q = poses["index_2"]
    shift = np.array([3e-4, -8e-4, 4e-4])
    poses["index_2"] = (p + shift, q)
    got = cert.certify(variant(reference, poses=poses), cfg, static=False)
    before = cert.certify(reference, cfg, static=False)
    for joint in ("index_pip", "index_dip"):            # index_2's joint to its parent and child
        i = axis_index(cfg, joint)
        assert got.separation[i] == pytest.approx(np.linalg.norm(shift), abs=before.separation[i])
    assert np.allclose(got.off_axis, before.off_axis, rtol=0, atol=1e-12)   # a translation turns no axis
    assert any(v.startswith("joint_separation") for v in bars.violations(got))


def test_phalanx_turned_off_its_hinge_axis(cfg, reference, bars):
    frames = cert.joint_frames(reference, cfg)
    i = axis_index(cfg, "index_pip")
    anchor, axis = frames.anchor[i], frames.axis[i]
    off = np.cross(axis, [0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.cross(axis, [1.0, 0.0, 0.0])
    angle = math.radians(3.0)
    poses = turned(reference, "index_2", rotation(off, angle), anchor)   # about the anchor itself
    got = cert.certify(variant(reference, poses=poses), cfg, static=False)
    before = cert.certify(reference, cfg, static=False)
    assert got.off_axis[i] == pytest.approx(angle, abs=before.off_axis[i] + 1e-9)
    assert got.separation[i] == pytest.approx(before.separation[i], abs=1e-9)
    assert any(v.startswith("joint_off_axis") for v in bars.violations(got))
    # a turn about the hinge axis itself is the joint's own motion: no drift
    along = cert.certify(variant(reference, poses=turned(reference, "index_2", rotation(axis, 0.3), anchor)),
                         cfg, static=False)
    # (an angle from arccos near 1 resolves ~sqrt(2 eps) = 2e-8 rad, hence 1e-7)
    assert along.off_axis[i] == pytest.approx(before.off_axis[i], abs=1e-7)


def test_universal_thumb_axes_no_longer_perpendicular(cfg, reference):
    frames = cert.joint_frames(reference, cfg)
    i = axis_index(cfg, "thumb_cmc_flex")
    normal = np.cross(frames.axis[i], frames.axis[i + 1])
    before = cert.certify(reference, cfg, static=False).off_axis[i]
    angle = math.radians(2.0)
    got = cert.certify(variant(reference, poses=turned(reference, "thumb_1", rotation(normal, angle),
                                                      frames.anchor[i])), cfg, static=False)
    assert got.off_axis[i] == got.off_axis[i + 1] == pytest.approx(angle, abs=before + 1e-9)


def test_torque_above_the_limit_and_unbalanced_force(cfg, reference, bars):
    doubled = [with_force(c, 2.0 * np.asarray(c.force)) if c.body == "little_3" else c
               for c in reference.contacts]
    got = cert.certify(variant(reference, doubled), cfg, static=False)
    assert got.torque_ratio > 1.5 and got.worst_torque_joint.startswith("little")
    assert got.torque_mismatch > 0.5                   # the reported torques no longer match
    little = sum(np.asarray(c.force) for c in reference.contacts if c.body == "little_3")
    assert got.force_residual == pytest.approx(np.linalg.norm(little) / reference.max_force, rel=1e-6)
    found = {v.split()[0] for v in bars.violations(got)}
    assert {"torque_ratio", "torque_mismatch", "force_residual"} <= found


def test_internal_loads_enter_the_torques_of_their_distal_side(cfg, reference):
    """An internal load (contract: body1, body2, position, normal, force on body1) between the
    index and middle fingertips moves the index joints' torques by its moment and the middle
    ones' by the opposite moment; the palm-side joints of neither finger see both."""
    p, _ = reference.body_poses["index_3"]
    force = np.array([0.0, 0.0, 3.0])
    loaded = variant(reference)
    loaded.internal_loads = [SimpleNamespace(body1="index_3", body2="middle_3", position=p,
                                             normal=np.array([1.0, 0.0, 0.0]), force=force)]
    got = cert.certify(loaded, cfg, static=False).torques
    base = cert.certify(reference, cfg, static=False).torques
    frames = cert.joint_frames(reference, cfg)
    for joint, sign in (("index_mcp", 1.0), ("index_dip", 1.0), ("middle_pip", -1.0)):
        i = axis_index(cfg, joint)
        expected = -sign * np.dot(np.cross(p - frames.anchor[i], force), frames.axis[i])
        assert got[i] - base[i] == pytest.approx(expected, abs=1e-12)
    i = axis_index(cfg, "ring_pip")
    assert got[i] == base[i]


def test_violations_treat_nan_as_failure(cfg, reference, bars):
    fine = cert.certify(reference, cfg, static=True)
    nan = dataclasses.replace(fine, static_ratio=math.nan)
    assert [v.split()[0] for v in bars.violations(nan) if v not in bars.violations(fine)] == ["static_ratio"]


# ------------------------------------------------------------------ (b) real evaluations

def real_requests(cfg):
    picks = ("jug/pitch0/pull_down/tilt20", "big_jug/pitch0/pull_up/tilt0",
             "incut_20/pitch0/pull_down/tilt0", "sloper_20/pitch0/pull_down/tilt20")
    bench = dict(simcore.benchmark_requests(cfg))
    out = [("reference", simcore.reference_request(cfg)),
           ("reference/gravity", simcore.reference_request(cfg, gravity=True))]
    return out + [(p, bench[p]) for p in picks]


@pytest.fixture(scope="module")
def real(cfg):
    return [(label, simcore.evaluate(req, cfg)) for label, req in real_requests(cfg)]


def test_certificate_of_real_evaluations(cfg, bars, real):
    for label, r in real:
        assert r.ok, (label, r.status_message)
        c = simcore.with_static_force(r, cfg)
        assert c.torque_mismatch <= bars.torque_mismatch, label
        assert c.force_residual <= bars.force_residual, label
        assert c.static_status == "optimal", label
        assert r.max_force <= bars.static_ratio * c.static_force, (label, r.max_force, c.static_force)


def test_static_force_lp_solution_is_admissible(cfg, real):
    """The LP's contact forces at F_static balance F_static e + weight, stay in the pyramid and
    keep every recomputed torque within its limit (the simulator's own acceptance: mu and the limits
    with simulation.yaml's coulomb_tolerance and torque_tolerance, the net force within
    equilibrium_force_residual of F + weight)."""
    mu = cfg.settings.mu * (1 + cfg.settings.coulomb_tolerance)
    tolerance = 1 + cfg.settings.torque_tolerance
    residual = cfg.settings.equilibrium_force_residual
    for label, r in real:
        frames = cert.joint_frames(r, cfg)
        tmap = cert.torque_map(r, cfg, frames)
        st = cert.static_force(r, cfg, frames, tmap)
        f = st.contact_forces
        weight = cert.hand_weight(r, cfg)
        total = f.sum(axis=0) + st.force * r.force_direction + weight
        load = st.force + np.linalg.norm(weight)
        assert np.linalg.norm(total) <= residual * load * (1 + 1e-6) + 1e-9, label
        assert np.linalg.norm(total) > 0.0, label    # the LP uses the tolerance: F_static is an upper bound
        for c, fc in zip(r.contacts, f):
            n = fc @ c.normal
            t1, t2 = cert.plane_space(c.normal)
            assert n >= -1e-7 and max(abs(fc @ t1), abs(fc @ t2)) <= mu * n + 1e-6, label
        assert np.all(np.abs(tmap.torques(f)) <= r.torque_limits * tolerance * (1 + 1e-6) + 1e-9), label


def test_certificate_attached_without_the_lp_by_default(cfg, reference):
    assert cert.settings(cfg).static_force_every_evaluation is False   # measured: see certificate.yaml
    c = reference.certificate
    assert c is not None and c.static_status == cert.NOT_COMPUTED and math.isnan(c.static_force)
    r = variant(reference)
    r.certificate = c
    first = simcore.with_static_force(r, cfg)
    assert first.static_status == "optimal" and simcore.with_static_force(r, cfg) is first


def test_failed_evaluation_has_no_certificate(cfg):
    r = simcore.evaluate(simcore.reference_request(cfg, palm_position_init=(0.0, 0.3, 0.3)), cfg)
    assert not r.ok and r.certificate is None and simcore.with_static_force(r, cfg) is None


# ------------------------------------------------------------------ pieces

def test_plane_space_is_odes():
    rng = np.random.default_rng(7)
    normals = rng.normal(size=(200, 3))
    normals = np.vstack((normals, np.eye(3), -np.eye(3), [[0.0, 0.6, 0.8], [0.6, 0.0, 0.8]]))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    path = ctypes.util.find_library("ode")
    assert path, "libode not found (make setup installs libode-dev, which simcore links)"
    lib = ctypes.CDLL(path)
    vec = ctypes.c_double * 4
    for n in normals:
        p, q = cert.plane_space(n)
        assert np.allclose([p @ p, q @ q, p @ n, q @ n, p @ q], [1, 1, 0, 0, 0], atol=1e-12)
        assert np.allclose(np.cross(n, p), q, atol=1e-12)
        op, oq = vec(), vec()
        lib.dPlaneSpace(vec(*n, 0.0), op, oq)
        assert np.allclose(p, list(op)[:3], rtol=0, atol=1e-15)
        assert np.allclose(q, list(oq)[:3], rtol=0, atol=1e-15)


def test_static_force_of_single_contacts(cfg, reference):
    """One contact: on the palm (no joint distal) only the tissue's normal-force cap bounds the
    LP (unbounded without it); on a fingertip pressing against e_force it holds what the weakest
    joint of that finger allows; a normal farther from -e_force than the pyramid's widest angle
    (atan(mu sqrt 2), its diagonals) holds nothing."""
    e = np.asarray(reference.force_direction)
    palm = reference.body_poses["palm"][0]
    c = simcore.Contact("palm", False, palm, -e, np.zeros(3), "handle")
    on_palm = variant(reference, [c])
    st = cert.static_force(on_palm, cfg, normal_force_cap=math.inf)
    assert st.status == "unbounded" and st.force == math.inf
    cap = cert.settings(cfg).max_contact_normal_force
    capped = cert.static_force(on_palm, cfg).force      # the balance's residual lets F exceed n a little
    assert cap * (1 - 1e-9) <= capped <= cap * (1 + 2 * cfg.settings.equilibrium_force_residual)
    tip = reference.contacts[0]
    one = variant(reference, [dataclasses.replace(tip, normal=-e)])
    frames = cert.joint_frames(one, cfg)
    G = cert.torque_map(one, cfg, frames).G[:, 0, :]
    limits = one.torque_limits * (1 + cfg.settings.torque_tolerance)   # the simulator's acceptance
    expected = np.min(limits / np.maximum(np.abs(G @ -e), 1e-300))
    # exactly along -e the weakest joint allows `expected`; the balance within the simulator's
    # residual lets the contact force tilt and shrink by about that residual, no more
    held = cert.static_force(one, cfg).force
    assert expected * (1 - 1e-9) <= held <= expected * (1 + 2 * cfg.settings.equilibrium_force_residual)
    angle = math.atan(cfg.settings.mu * (1 + cfg.settings.coulomb_tolerance) * math.sqrt(2)) + 0.1
    side = np.cross(e, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    tilted = -math.cos(angle) * e + math.sin(angle) * side
    sliding = variant(reference, [dataclasses.replace(tip, normal=tilted)])
    st = cert.static_force(sliding, cfg)
    assert st.status == "optimal" and st.force == 0.0
    assert cert.certify(sliding, cfg, static=True).static_ratio == math.inf


#: A default search's answer (down, pull 10 deg from the palm, twist 15 deg; seed 1; the strength
#: of its day, 1.92) whose ring fingertip reaches from the handle's top to the wall: without the
#: normal-force cap the LP loads that pair with 38 kN of self-balanced squeeze and F_static is 641 N
#: against F_max 110 N.
WEDGED_RING_TIP = dict(
    strength=1.92,
    hand_orientation=(-0.011376107230962199, -0.9876721143508956, 0.08641011328638346, 0.13002950065171948),
    force_direction=(0.0, -0.984807753012208, 0.17364817766693033),
    palm_position_init=(0.005613959898113232, -0.09202943977538847, 0.06014934526130554),
    finger_angles_target=[-0.036219056798449084, 1.7453013411130307, -0.523591525286783, -0.057849275436119084,
                          1.745267444593706, -0.5235952628852037, -0.03145149919098509, 1.745287263435953,
                          -0.5235112460425911, 0.14760140079167314, 1.6308440224929828, -0.4063002726760767,
                          0.4996066192242798, 0.19761637035665763, 0.46737469883571814, 0.5689849326313774])


def test_a_wedged_phalanx_carries_no_more_than_the_tissue_cap(cfg):
    """A real jam: the ring fingertip touches the handle's top (normal +y) and the wall (+z). The
    uncapped LP squeezes it between the two by far more than any hand can (a load path that no
    torque-limited joint sees); with the cap every contact stays within it, F_static drops and
    still bounds the simulator's F_max."""
    r = simcore.evaluate(simcore.EvaluationRequest(**WEDGED_RING_TIP), cfg)
    assert r.ok
    others = {c.other for c in r.contacts if c.body == "ring_3"}
    assert others == {"handle", "wall"}, others
    cap = cert.settings(cfg).max_contact_normal_force
    normals = np.array([c.normal for c in r.contacts])
    free = cert.static_force(r, cfg, normal_force_cap=math.inf)
    assert np.max(np.einsum("cj,cj->c", free.contact_forces, normals)) > 10 * cap
    capped = cert.static_force(r, cfg)
    assert capped.status == "optimal" and math.isfinite(capped.force)
    assert np.all(np.einsum("cj,cj->c", capped.contact_forces, normals) <= cap * (1 + 1e-9))
    assert r.max_force <= capped.force < free.force


def test_a_hand_built_wedge_holds_only_what_its_capped_friction_carries(cfg, reference):
    """The palm wedged in the corner between the wall (normal +z) and the handle's top (+y), pulled
    sideways along the wall (+x): neither surface resists that pull by its normal, only by friction,
    and friction needs a normal force that only a self-balanced squeeze of the two contacts gives.
    Uncapped, the squeeze has no limit and neither has F_static; capped, each contact's friction is
    at most mu x cap along x (one of ODE's pyramid tangents for both normals)."""
    cap = cert.settings(cfg).max_contact_normal_force
    mu = cfg.settings.mu * (1 + cfg.settings.coulomb_tolerance)
    palm = np.asarray(reference.body_poses["palm"][0])
    corner = [simcore.Contact("palm", False, palm - np.array([0.0, 0.0, 0.02]), np.array([0.0, 0.0, 1.0]),
                              np.zeros(3), "wall"),
              simcore.Contact("palm", False, palm - np.array([0.0, 0.02, 0.0]), np.array([0.0, 1.0, 0.0]),
                              np.zeros(3), "handle")]
    wedged = dataclasses.replace(variant(reference, corner), force_direction=np.array([1.0, 0.0, 0.0]))
    free = cert.static_force(wedged, cfg, normal_force_cap=math.inf)
    assert free.status == "unbounded"
    capped = cert.static_force(wedged, cfg)
    assert capped.status == "optimal"
    assert 2 * mu * cap * (1 - 1e-9) <= capped.force <= 2 * mu * cap * (1 + 2 * cfg.settings.equilibrium_force_residual)


def test_the_normal_force_cap_is_validated(cfg, tmp_path):
    for bad in (0.0, -1.0, ".nan"):
        (tmp_path / "certificate.yaml").write_text(
            (Path(cfg.directory) / "certificate.yaml").read_text().replace(
                "max_contact_normal_force: 420.0", f"max_contact_normal_force: {bad}"))
        with pytest.raises(ValueError, match="max_contact_normal_force"):
            cert._settings_of(str(tmp_path / "certificate.yaml"), 0.01, 1e-6)


def test_missing_settings_file_is_named(cfg, tmp_path):
    with pytest.raises(FileNotFoundError, match="certificate.yaml"):
        cert.settings(SimpleNamespace(directory=tmp_path, settings=cfg.settings))
