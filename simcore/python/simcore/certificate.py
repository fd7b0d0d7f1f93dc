"""Physics certificate of one evaluation (issue 10), computed from outside the simulator.

From what an :class:`simcore.EvaluationResult` exposes (contacts, finger-finger internal loads,
body poses, joint torques, F_max, e_force, gravity) and the hand model of the config (zero-pose
bodies and joint axes in the palm frame), :func:`certify` checks the state reported at F_max:

* ``force_residual``: |sum of contact forces on the hand + F e_force + weight| / max(F, weight).
  The held orientation is carried by the orientation lock (the arm), so only the force balance is
  an equilibrium condition; moments are not.
* ``friction_ratio_pyramid``: max over contacts of max(|f.t1|, |f.t2|) / (mu n), with t1, t2 ODE's
  own tangent directions (:func:`plane_space`, ODE 0.16's ``dPlaneSpace`` of the normal) and
  n = f.normal; ``friction_ratio_cone``: max |f_t| / (mu n).
* ``torque_ratio``: max |tau_i| / limit_i with tau_i recomputed from the contacts, the internal
  loads and the weights of the bodies distal of joint i (the C++ formula, ``compute_joint_torques``:
  tau_i = -sum_distal ((p - a) x f) . u), and ``torque_mismatch`` = max |tau - reported| / limit.
* ``joint_off_axis`` (rad): per hinge the angle between its axis carried by the parent and by the
  child; for the universal thumb CMC the deviation of its two axes from perpendicular.
  ``joint_separation`` (m): distance between a joint's anchor carried by the parent and the child.
* ``static_force`` F_static: the largest F the same contact set can hold (:func:`static_force`,
  a linear program) and ``static_ratio`` = F_max / F_static.

Joint frames follow ODE's accessors, which the simulator uses: the anchor and a hinge's axis as
carried by the parent (body 1), a universal joint's first axis by the parent, its second by the
child. Pure numpy/scipy; no ROS.
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .rotation import conjugate, rotate

SQRT1_2 = math.sqrt(0.5)   # ODE's M_SQRT1_2 in dPlaneSpace
NOT_COMPUTED = "not computed"   # static_status when the LP did not run
# the scalar figures a published grip carries (GripEvaluation fields, atlas columns)
PUBLISHED_FIELDS = ("force_residual", "friction_ratio_pyramid", "friction_ratio_cone", "torque_ratio",
                    "joint_off_axis", "joint_separation", "static_force", "static_ratio")


# --------------------------------------------------------------------------------------------
# settings (config/certificate.yaml)

@dataclass(frozen=True)
class Acceptance:
    """The bars of issue 10 deliverable 4 (``acceptance:`` of certificate.yaml)."""

    friction_ratio: float
    force_residual: float
    torque_ratio: float          # 1 + simulation.yaml torque_tolerance
    joint_off_axis: float        # rad
    joint_separation: float      # m
    static_ratio: float
    torque_mismatch: float

    def violations(self, cert: "Certificate") -> List[str]:
        """Every bar ``cert`` misses, as 'name value > bar' texts (empty: it passes)."""
        checks = (("friction_ratio_pyramid", cert.friction_ratio_pyramid, self.friction_ratio),
                  ("force_residual", cert.force_residual, self.force_residual),
                  ("torque_ratio", cert.torque_ratio, self.torque_ratio),
                  ("torque_mismatch", cert.torque_mismatch, self.torque_mismatch),
                  ("joint_off_axis", cert.joint_off_axis, self.joint_off_axis),
                  ("joint_separation", cert.joint_separation, self.joint_separation),
                  ("static_ratio", cert.static_ratio, self.static_ratio))
        return [f"{name} {value:.6g} > {bar:.6g}" for name, value, bar in checks
                if not value <= bar]   # NaN fails too


@dataclass(frozen=True)
class CertificateSettings:
    """``numerics:`` and ``acceptance:`` of config/certificate.yaml."""

    friction_force_floor: float            # N: simulation.yaml coulomb_abs_tolerance, the simulator's own
    static_force_every_evaluation: bool
    max_contact_normal_force: float        # N: F_static's bound on one contact's normal force
    acceptance: Acceptance


@functools.lru_cache(maxsize=16)
def _settings_of(path: str, torque_tolerance: float, friction_floor: float) -> CertificateSettings:
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: the physics certificate's settings are missing")
    with open(p, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh) or {}
    try:
        num, acc = data["numerics"], data["acceptance"]
        acceptance = Acceptance(
            friction_ratio=float(acc["friction_ratio"]), force_residual=float(acc["force_residual"]),
            torque_ratio=1.0 + float(torque_tolerance),
            joint_off_axis=math.radians(float(acc["joint_off_axis_deg"])),
            joint_separation=float(acc["joint_separation"]), static_ratio=float(acc["static_ratio"]),
            torque_mismatch=float(acc["torque_mismatch"]))
        return CertificateSettings(
            friction_force_floor=float(friction_floor),
            static_force_every_evaluation=bool(num["static_force_every_evaluation"]),
            max_contact_normal_force=_positive(num["max_contact_normal_force"], "max_contact_normal_force"),
            acceptance=acceptance)
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{p}: bad or missing certificate setting ({exc!r})") from None


def _positive(value, name: str) -> float:
    v = float(value)
    if not (v > 0):   # NaN fails too; inf is allowed (no bound)
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return v


def settings(cfg) -> CertificateSettings:
    """The certificate settings of a simcore config (its folder's certificate.yaml; cached)."""
    return _settings_of(str(Path(cfg.directory) / "certificate.yaml"),
                        float(cfg.settings.torque_tolerance), float(cfg.settings.coulomb_abs_tolerance))


# --------------------------------------------------------------------------------------------
# result

@dataclass
class Certificate:
    """The physics certificate of one evaluation at F_max (see the module docstring)."""

    force_residual: float
    friction_ratio_pyramid: float
    friction_ratio_cone: float
    torque_ratio: float
    torque_mismatch: float
    joint_off_axis: float               # rad
    joint_separation: float             # m
    static_force: float                 # N; inf: unbounded LP; 0.0: infeasible; NaN: not computed
    static_ratio: float                 # F_max / F_static
    static_status: str                  # "optimal", "infeasible", "unbounded", "not computed", or
                                        # HiGHS' message (a solver failure: static_force NaN)
    static_time: float                  # s spent on the LP (0.0 when not computed)
    torques: np.ndarray                 # (16,) recomputed joint torques, N m
    off_axis: np.ndarray                # (16,) per axis, rad (both thumb_cmc axes: the universal's)
    separation: np.ndarray              # (16,) per axis, m
    friction_pyramid: np.ndarray        # (contacts,) per contact
    friction_cone: np.ndarray           # (contacts,)
    worst_friction_contact: int         # index into result.contacts (-1: none)
    worst_torque_joint: str
    worst_off_axis_joint: str
    worst_separation_joint: str


# --------------------------------------------------------------------------------------------
# geometry

def plane_space(n: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """ODE 0.16's dPlaneSpace: two unit tangents (p, q) of unit normal n, q = n x p; these are
    the friction directions of a contact joint without dContactFDir1."""
    n = np.asarray(n, dtype=float)
    if abs(n[2]) > SQRT1_2:
        a = n[1] * n[1] + n[2] * n[2]   # choose p in the y-z plane
        k = 1.0 / math.sqrt(a)
        p = np.array([0.0, -n[2] * k, n[1] * k])
        q = np.array([a * k, -n[0] * p[2], n[0] * p[1]])
    else:
        a = n[0] * n[0] + n[1] * n[1]   # choose p in the x-y plane
        k = 1.0 / math.sqrt(a)
        p = np.array([-n[1] * k, n[0] * k, 0.0])
        q = np.array([-n[2] * p[1], n[2] * p[0], a * k])
    return p, q


@dataclass(frozen=True)
class _Model:
    """The hand model of a config as arrays (zero pose in the palm frame)."""

    names: Tuple[str, ...]          # bodies
    position0: np.ndarray           # (bodies, 3)
    orientation0: np.ndarray        # (bodies, 4) xyzw
    mass: np.ndarray                # (bodies,)
    axis_names: Tuple[str, ...]
    parent: np.ndarray              # (axes,) body index
    child: np.ndarray
    anchor0: np.ndarray             # (axes, 3)
    axis0: np.ndarray               # (axes, 3)
    universal2: np.ndarray          # (axes,) bool: the second axis of a universal joint (child-carried)
    distal: np.ndarray              # (axes, bodies) bool: body distal of the axis


def _model(cfg) -> _Model:
    bodies, axes = cfg.model.bodies, cfg.model.axes
    parent = np.array([a.parent for a in axes])
    child = np.array([a.child for a in axes])
    # the simulator's universal joint: two consecutive axes with the same parent and child
    universal2 = np.r_[False, (parent[1:] == parent[:-1]) & (child[1:] == child[:-1])]
    distal = np.zeros((len(axes), len(bodies)), dtype=bool)
    distal[np.arange(len(axes)), child] = True
    while True:    # the child and everything attached further out
        before = distal.copy()
        distal[:, child] |= distal[:, parent]
        if (distal == before).all():
            break
    return _Model(names=tuple(b.name for b in bodies),
                  position0=np.array([b.position for b in bodies], dtype=float),
                  orientation0=np.array([b.orientation for b in bodies], dtype=float),
                  mass=np.array([b.mass for b in bodies], dtype=float),
                  axis_names=tuple(a.name for a in axes), parent=parent, child=child,
                  anchor0=np.array([a.anchor for a in axes], dtype=float),
                  axis0=np.array([a.axis for a in axes], dtype=float),
                  universal2=universal2, distal=distal)


def _carry(model: _Model, poses: Tuple[np.ndarray, np.ndarray], body: np.ndarray, x: np.ndarray,
           point: np.ndarray) -> np.ndarray:
    """Rows of x (palm frame, zero pose) carried with bodies `body` to their poses at F_max;
    `point` (0/1 per row) says whether a row is a point (moves with the body) or a direction."""
    p, q = poses
    m = point[:, None]
    local = rotate(conjugate(model.orientation0[body]), x - m * model.position0[body])
    return rotate(q[body], local) + m * p[body]


@dataclass
class JointFrames:
    """World anchors and axes of the joint axes at F_max."""

    anchor: np.ndarray          # (axes, 3) anchor carried by the parent (the simulator's)
    axis: np.ndarray            # (axes, 3) axis as the simulator uses it (ODE's accessors)
    off_axis: np.ndarray        # (axes,) rad
    separation: np.ndarray      # (axes,) m
    distal: np.ndarray          # (axes, bodies) bool


def _poses(result, model: _Model) -> Tuple[np.ndarray, np.ndarray]:
    poses = [result.body_poses[name] for name in model.names]
    return (np.array([np.asarray(p[0], float) for p in poses]),
            np.array([np.asarray(p[1], float) for p in poses]))


def joint_frames(result, cfg, model: Optional[_Model] = None) -> JointFrames:
    model = model or _model(cfg)
    poses = _poses(result, model)
    n = len(model.axis_names)
    # anchors and axes carried by the parent and by the child, in one batch
    bodies = np.concatenate((model.parent, model.child, model.parent, model.child))
    x = np.concatenate((model.anchor0, model.anchor0, model.axis0, model.axis0))
    point = np.r_[np.ones(2 * n), np.zeros(2 * n)]
    world = _carry(model, poses, bodies, x, point)
    anchor_p, anchor_c, axis_p, axis_c = world[:n], world[n:2 * n], world[2 * n:3 * n], world[3 * n:]
    separation = np.linalg.norm(anchor_p - anchor_c, axis=1)
    cos = np.clip(np.sum(axis_p * axis_c, axis=1), -1.0, 1.0)
    off_axis = np.arccos(cos)                    # hinge: the same axis seen from both bodies
    axis = np.where(model.universal2[:, None], axis_c, axis_p)
    # universal joint: axis 1 (parent) and axis 2 (child) should stay perpendicular
    second = np.flatnonzero(model.universal2)
    dev = np.abs(np.arcsin(np.clip(np.sum(axis_p[second - 1] * axis_c[second], axis=1), -1.0, 1.0)))
    off_axis[second] = off_axis[second - 1] = dev
    return JointFrames(anchor=anchor_p, axis=axis, off_axis=off_axis, separation=separation,
                       distal=model.distal)


# --------------------------------------------------------------------------------------------
# torques: tau = sum_c G[:, c] . f_c + tau0 (linear in the contact forces)

def _moment_rows(frames: JointFrames, bodies: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(axes, k, 3): [i, c] maps a force on body bodies[c] at points[c] to its torque about axis i
    (0 unless the body is distal of i): tau_i = -((p - a) x f) . u = f . ((p - a) x u)."""
    rows = np.cross(points[None, :, :] - frames.anchor[:, None, :], frames.axis[:, None, :])
    return rows * frames.distal[:, bodies][:, :, None]


@dataclass
class TorqueMap:
    G: np.ndarray         # (axes, contacts, 3)
    tau0: np.ndarray      # (axes,) internal loads + weights (constant in stage 2)

    def torques(self, forces: np.ndarray) -> np.ndarray:
        return np.einsum("icj,cj->i", self.G, forces) + self.tau0


def torque_map(result, cfg, frames: JointFrames, model: Optional[_Model] = None) -> TorqueMap:
    model = model or _model(cfg)
    index = {name: k for k, name in enumerate(model.names)}
    contacts = result.contacts
    G = _moment_rows(frames, np.array([index[c.body] for c in contacts], dtype=int),
                     np.array([np.asarray(c.position, float) for c in contacts]).reshape(-1, 3))
    tau0 = np.zeros(len(model.axis_names))
    loads = result.internal_loads
    if loads:
        points = np.array([np.asarray(l.position, float) for l in loads])
        force = np.array([np.asarray(l.force, float) for l in loads])
        # body1 gets +force, body2 -force: across a joint only the distal one's side counts
        for side, sign in (("body1", 1.0), ("body2", -1.0)):
            rows = _moment_rows(frames, np.array([index[getattr(l, side)] for l in loads]), points)
            tau0 += sign * np.einsum("icj,cj->i", rows, force)
    if result.gravity:
        weight = np.zeros((len(model.names), 3))
        weight[:, 1] = -model.mass * float(cfg.settings.gravity)
        rows = _moment_rows(frames, np.arange(len(model.names)), _poses(result, model)[0])
        tau0 += np.einsum("icj,cj->i", rows, weight)
    return TorqueMap(G=G, tau0=tau0)


def hand_weight(result, cfg, model: Optional[_Model] = None) -> np.ndarray:
    """The hand's weight (wall frame, N): -y_wall x total mass x g when gravity is on."""
    if not result.gravity:
        return np.zeros(3)
    model = model or _model(cfg)
    return np.array([0.0, -float(model.mass.sum()) * float(cfg.settings.gravity), 0.0])


# --------------------------------------------------------------------------------------------
# friction

def friction_ratios(result, mu: float, floor: float) -> Tuple[np.ndarray, np.ndarray]:
    """(pyramid, cone) ratio per contact; a friction component <= floor is not judged (0), one
    above it on a contact with n <= 0 is inf."""
    m = len(result.contacts)
    pyramid, cone = np.zeros(m), np.zeros(m)
    for c, contact in enumerate(result.contacts):
        normal = np.asarray(contact.normal, float)
        f = np.asarray(contact.force, float)
        n = float(f @ normal)
        t1, t2 = plane_space(normal)
        components = np.array([abs(f @ t1), abs(f @ t2)])
        tangential = float(np.linalg.norm(f - n * normal))
        pyramid[c] = max(_ratio(x, n, mu, floor) for x in components)
        cone[c] = _ratio(tangential, n, mu, floor)
    return pyramid, cone


def _ratio(friction: float, n: float, mu: float, floor: float) -> float:
    if friction <= floor:
        return 0.0
    return friction / (mu * n) if n > 0 else math.inf


# --------------------------------------------------------------------------------------------
# static force: a linear program

@dataclass
class StaticForce:
    force: float            # N; inf unbounded, 0.0 infeasible, NaN failed
    status: str
    contact_forces: np.ndarray   # (contacts, 3) the LP's admissible distribution (NaN if none)
    time: float             # s


def static_force(result, cfg, frames: Optional[JointFrames] = None,
                 tmap: Optional[TorqueMap] = None, model: Optional[_Model] = None,
                 normal_force_cap: Optional[float] = None) -> StaticForce:
    """The largest support force F the result's contact set can hold: variables per contact the
    normal force 0 <= l_n <= cap and two pyramid components l_1, l_2 (ODE's t1, t2) with
    |l_k| <= mu l_n, and F >= 0; equalities: the force balance (with the hand's weight); inequalities: the 16 joint
    torques (linear in the contact forces, internal loads and weights constant as in stage 2)
    within +-limit. mu, the limits and the balance are the simulator's own acceptance
    (simulation.yaml's coulomb_tolerance and torque_tolerance on top, and each component of the net
    force within equilibrium_force_residual / sqrt(3) of (F + weight), which bounds its norm by the
    simulator's residual of max(F, weight) at most twice): a grip on the boundary of its friction
    cone, which the simulator holds within them, is otherwise infeasible in the strict program
    (measured: a one-fingertip grip held at 2.74 N on its cone with a 0.4 % residual had F_static 0).
    Maximise F (scipy.optimize.linprog, HiGHS). An infeasible program (the contacts cannot even hold
    F = 0) gives 0.0, an unbounded one (no joint limits the load) inf.

    The cap (certificate.yaml ``max_contact_normal_force``; ``normal_force_cap`` overrides it, inf:
    none) is the tissue's: without it a phalanx wedged between two surfaces whose friction cones
    hold opposite forces (a fingertip from the handle's top to the wall) carries a self-balanced
    squeeze of any size, which no torque-limited joint sees and which buys any friction; an
    optimiser found such a jam holding 13.7 kN. With it, load paths that bypass the joints (the
    palm, a wedge) carry at most the cap per contact."""
    from scipy.optimize import linprog  # noqa: PLC0415 - only when the LP runs

    t0 = time.perf_counter()
    model = model or _model(cfg)
    frames = frames or joint_frames(result, cfg, model)
    tmap = tmap or torque_map(result, cfg, frames, model)
    mu = float(cfg.settings.mu) * (1.0 + float(cfg.settings.coulomb_tolerance))
    m = len(result.contacts)
    nvar = 3 * m + 1
    basis = np.zeros((m, 3, 3))            # rows: normal, t1, t2 of each contact
    for c, contact in enumerate(result.contacts):
        normal = np.asarray(contact.normal, float)
        basis[c] = np.vstack((normal, *plane_space(normal)))
    # net force = B^T l + F e + weight, each component within eps (F + |weight|)
    weight = hand_weight(result, cfg, model)
    eps = float(cfg.settings.equilibrium_force_residual) / math.sqrt(3.0)
    a_net = np.zeros((3, nvar))
    a_net[:, :3 * m] = basis.reshape(3 * m, 3).T
    a_net[:, -1] = np.asarray(result.force_direction, float)
    slack = np.zeros((3, nvar))
    slack[:, -1] = eps
    b_net = eps * float(np.linalg.norm(weight))
    # torques: G_i . (B^T l) = (G_i B^T) . l
    t_rows = np.zeros((len(tmap.tau0), nvar))
    if m:
        t_rows[:, :3 * m] = np.einsum("icj,ckj->ick", tmap.G, basis).reshape(len(tmap.tau0), 3 * m)
    limits = np.asarray(result.torque_limits, float) * (1.0 + float(cfg.settings.torque_tolerance))
    friction = np.zeros((4 * m, nvar))
    for c in range(m):
        for r, (k, sign) in enumerate(((1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0))):
            friction[4 * c + r, 3 * c + k] = sign
            friction[4 * c + r, 3 * c] = -mu
    a_ub = np.vstack((t_rows, -t_rows, friction, a_net - slack, -a_net - slack))
    b_ub = np.concatenate((limits - tmap.tau0, limits + tmap.tau0, np.zeros(4 * m),
                           -weight + b_net, weight + b_net))
    cap = settings(cfg).max_contact_normal_force if normal_force_cap is None else float(normal_force_cap)
    cap = None if math.isinf(cap) else cap        # linprog: None is no bound
    bounds = [(0.0, cap) if k % 3 == 0 else (None, None) for k in range(3 * m)] + [(0.0, None)]
    objective = np.zeros(nvar)
    objective[-1] = -1.0
    res = linprog(objective, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
    forces = np.full((m, 3), math.nan)
    if res.status == 0:
        force, status = max(0.0, float(res.x[-1])), "optimal"   # HiGHS may return -0.0 or -1e-12
        forces = np.einsum("ck,ckj->cj", res.x[:3 * m].reshape(m, 3), basis)
    elif res.status == 2:
        force, status = 0.0, "infeasible"
    elif res.status == 3:
        force, status = math.inf, "unbounded"
    else:
        force, status = math.nan, str(res.message)
    return StaticForce(force, status, forces, time.perf_counter() - t0)


# --------------------------------------------------------------------------------------------
# the certificate

def _worst(values: np.ndarray, names: Sequence[str]) -> Tuple[float, str]:
    if not len(values):
        return 0.0, ""
    k = int(np.argmax(values))
    return float(values[k]), names[k]


def certify(result, cfg, static: Optional[bool] = None) -> Certificate:
    """The physics certificate of ``result`` (its state at F_max) under the model of ``cfg``.
    ``static``: solve the F_static LP (None: certificate.yaml static_force_every_evaluation)."""
    s = settings(cfg)
    static = s.static_force_every_evaluation if static is None else bool(static)
    model = _model(cfg)
    frames = joint_frames(result, cfg, model)
    tmap = torque_map(result, cfg, frames, model)
    forces = np.array([np.asarray(c.force, float) for c in result.contacts]).reshape(-1, 3)
    F = float(result.max_force)
    weight = hand_weight(result, cfg, model)
    total = forces.sum(axis=0) + F * np.asarray(result.force_direction, float) + weight
    scale = max(F, float(np.linalg.norm(weight)))
    norm_total = float(np.linalg.norm(total))
    residual = norm_total / scale if scale > 0 else (0.0 if norm_total == 0 else math.inf)
    pyramid, cone = friction_ratios(result, float(cfg.settings.mu), s.friction_force_floor)
    limits = np.asarray(result.torque_limits, float)
    torques = tmap.torques(forces)
    names = model.axis_names
    torque_ratio, worst_torque = _worst(np.abs(torques) / limits, names)
    mismatch = float(np.max(np.abs(torques - np.asarray(result.joint_torques, float)) / limits))
    off_axis, worst_off = _worst(frames.off_axis, names)
    separation, worst_sep = _worst(frames.separation, names)
    if static:
        st = static_force(result, cfg, frames, tmap, model)
        f_static, status, lp_time = st.force, st.status, st.time
    else:
        f_static, status, lp_time = math.nan, NOT_COMPUTED, 0.0
    if math.isnan(f_static):
        ratio = math.nan
    elif f_static > 0:
        ratio = F / f_static
    else:
        ratio = math.inf if F > 0 else math.nan
    return Certificate(
        force_residual=residual,
        friction_ratio_pyramid=float(pyramid.max()) if len(pyramid) else 0.0,
        friction_ratio_cone=float(cone.max()) if len(cone) else 0.0,
        torque_ratio=torque_ratio, torque_mismatch=mismatch,
        joint_off_axis=off_axis, joint_separation=separation,
        static_force=f_static, static_ratio=ratio, static_status=status, static_time=lp_time,
        torques=torques, off_axis=frames.off_axis, separation=frames.separation,
        friction_pyramid=pyramid, friction_cone=cone,
        worst_friction_contact=int(np.argmax(pyramid)) if len(pyramid) else -1,
        worst_torque_joint=worst_torque, worst_off_axis_joint=worst_off,
        worst_separation_joint=worst_sep)


def with_static_force(result, cfg) -> Optional[Certificate]:
    """``result.certificate`` with F_static: solves the LP unless it already ran (for published
    grips when certificate.yaml computes it only on demand). None for a result that is not OK."""
    if not result.ok:
        return None
    if result.certificate is None or result.certificate.static_status == NOT_COMPUTED:
        result.certificate = certify(result, cfg, static=True)
    return result.certificate
