"""The grip atlas (issue 6): Algorithm 2 solved in advance over a grid of cases, on Dask.

The paper's conclusion: solve the grip problem in advance for many hand orientations, pull
directions and handle types, and let a full-body climber model look the answer up. A **spec**
(YAML, ``config/atlas_default.yaml``) names the axes of the case set; every case is one
``find_max_force`` run with its own seed, derived from the case's inputs only, so a result never
depends on which worker ran it or in which order.

Case parametrisation (wall frame as in DESIGN.md; angles in degrees in the spec and the table):

* ``direction`` ``down`` / ``up`` and ``pull_angle_deg`` (e_force out of the wall plane, 0 =
  along the wall) and ``pull_side_deg`` (e_force turned sideways, towards +x_wall; 0 = in the
  wall's vertical plane, the paper's "pulling sideways is not allowed") give e_force:
  down = (cos a sin s, -cos a cos s, sin a), up = (cos a sin s, cos a cos s, sin a).
* The palm: y_palm = -e_force, z_palm facing the wall (the part of -z_wall perpendicular to
  y_palm), then turned by ``twist_deg`` about y_palm, then by ``pull_palmar_deg`` about x_palm
  and ``pull_radial_deg`` about z_palm. With the last two at 0 the pull acts "along the palm,
  pulling" (the paper's convention); otherwise e_force in the palm frame is
  (-cos p sin r, -cos p cos r, sin p): tilted towards the palmar side (+z_palm) and towards the
  -x_palm (the little-finger side of a right hand). With side = palmar = radial = 0 this is the pose of the
  Table 2 sampler's cases (:mod:`hand_grip_node.sampling` calls :func:`case_pose`).
* ``handle`` (names: presets of ``config/handles.yaml``, "" = its default, or a geometry given in
  the spec), ``gravity`` and ``strength`` (the joint-torque factor of a climber profile;
  ``config`` = the ``strength:`` of ``config/joints.yaml``).

Results go to one Parquet file, one row per case (with the best grip's physics certificate,
F_static included: simcore/README.md "Physics certificate"), with provenance (config hash, package
versions, the spec) in the file metadata. Finished cases are first written one file each into
``<out>.parts/`` (atomically, by the client, so a remote cluster needs no shared disk); an
interrupted sweep loses nothing finished and a rerun computes only the missing cases, then
merges everything into ``<out>``.

CLI (mounted as ``hand-grip atlas`` by cli.py; also ``python -m hand_grip_node.atlas``)::

    hand-grip atlas config/atlas_default.yaml --out data/atlas_default.parquet [--workers 2]
    hand-grip atlas SPEC --scheduler tcp://HOST:PORT      # an existing Dask cluster

No ROS in here.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import importlib.util
import itertools
import json
import math
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import yaml

from .optimiser import matrix_quaternion, simulator_config
from .synergies import JOINT_NAMES, load_yaml, resolve_config_dir
from .vectors import scaled_norm

FORMAT = "hand_grip_atlas/1"
METADATA_KEY = b"hand_grip_atlas"
#: Continuous axes (interpolated by the lookup), in the order of the normalised input space.
CONTINUOUS_AXES = ("pull_angle_deg", "pull_side_deg", "twist_deg", "pull_palmar_deg",
                   "pull_radial_deg", "strength")
#: Categorical axes (a query must match one of the atlas' values exactly).
CATEGORICAL_AXES = ("handle", "gravity", "direction")
AXIS_DEFAULTS = {"pull_angle_deg": 0.0, "pull_side_deg": 0.0, "twist_deg": 0.0,
                 "pull_palmar_deg": 0.0, "pull_radial_deg": 0.0, "strength": "config",
                 "gravity": False, "direction": "down"}
#: Span used to normalise an axis that the atlas samples at a single value (for distances only).
#: Estimate: 90 deg is the whole range of a pull angle (along the wall .. straight out of it);
#: 1.0 of strength = the average-population torques (DESIGN.md's one `strength` factor).
NOMINAL_SPAN = {"strength": 1.0}
NOMINAL_SPAN_DEG = 90.0
#: e_force may not point (nearly) straight out of the wall: the palm frame is undefined there.
MAX_PULL_ANGLE_DEG = 85.0


# ----------------------------------------------------------------------------- geometry
def pull_direction(direction: str, pull_angle_deg: float, pull_side_deg: float = 0.0) -> np.ndarray:
    """Unit e_force (wall frame) of a case."""
    a, s = math.radians(pull_angle_deg), math.radians(pull_side_deg)
    sign = 1.0 if direction == "up" else -1.0
    return np.array([math.cos(a) * math.sin(s), sign * math.cos(a) * math.cos(s), math.sin(a)])


def _rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pull_frame(e: np.ndarray) -> np.ndarray:
    """Palm frame with y = -e and z facing the wall (columns x, y, z in the wall frame)."""
    y = -np.asarray(e, dtype=float)
    z = np.array([0.0, 0.0, -1.0]) + y[2] * y          # -z_wall minus its part along y
    n = float(np.linalg.norm(z))
    if n < 1e-9:                                        # pull straight out of the wall
        z = np.array([0.0, -1.0 if y[1] <= 0 else 1.0, 0.0])
        n = 1.0
    z = z / n
    return np.column_stack([np.cross(y, z), y, z])


def case_pose(direction, pull_angle_deg, twist_deg=0.0, pull_side_deg=0.0, pull_palmar_deg=0.0,
              pull_radial_deg=0.0):
    """(hand_orientation quaternion (x, y, z, w), unit e_force) of a case."""
    e = pull_direction(direction, pull_angle_deg, pull_side_deg)
    rot = (pull_frame(e) @ _rot_y(math.radians(twist_deg)) @ _rot_x(math.radians(pull_palmar_deg))
           @ _rot_z(math.radians(pull_radial_deg)))
    return matrix_quaternion(rot), tuple(float(v) for v in e)


# Shortest quaternion and non-zero force direction a query may give; as the node's
# limits.direction_norm_min (config/hand_grip_node.yaml): far below any intended input.
MIN_NORM = 1e-9


def pose_coordinates(hand_orientation: Sequence[float], force_direction: Sequence[float]) -> dict:
    """The inverse of :func:`case_pose`: the atlas coordinates of a query.

    ``force_direction`` all zero means -y_palm (DESIGN.md). Returns direction, pull_angle_deg,
    pull_side_deg, twist_deg, pull_palmar_deg, pull_radial_deg (angles in (-180, 180]).
    Norms are scaled first (:func:`vectors.scaled_norm`), so extreme finite inputs work.
    """
    q = [float(v) for v in hand_orientation]
    n, unit = scaled_norm(q) if all(math.isfinite(v) for v in q) else (math.nan, None)
    if not n >= MIN_NORM:
        raise ValueError("hand_orientation: must be a finite, non-zero quaternion (x, y, z, w)")
    qx, qy, qz, qw = (float(v) for v in unit)
    # palm axes in the wall frame (columns of the rotation matrix)
    px = (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qz * qw), 2 * (qx * qz - qy * qw))
    py = (2 * (qx * qy - qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qx * qw))
    pz = (2 * (qx * qz + qy * qw), 2 * (qy * qz - qx * qw), 1 - 2 * (qx * qx + qy * qy))
    e = [float(v) for v in force_direction]
    if not all(math.isfinite(v) for v in e):
        raise ValueError("force_direction: must be 3 finite numbers")
    en, unit = scaled_norm(e)
    if 0.0 < en < MIN_NORM:
        raise ValueError(f"force_direction: has norm {en:.3g}: too short to give a direction "
                         "(use all zero for the default -y_palm)")
    ex, ey, ez = (-py[0], -py[1], -py[2]) if en == 0.0 else (float(v) for v in unit)
    direction = "up" if ey > 0.0 else "down"
    a = math.degrees(math.asin(max(-1.0, min(1.0, ez))))
    s = math.degrees(math.atan2(ex, abs(ey))) if (ex or ey) else 0.0
    # pull frame (pull_frame(e)): y0 = -e, z0 = unit(-z_wall + y0_z y0), x0 = y0 x z0
    y0 = (-ex, -ey, -ez)
    z0 = (y0[2] * y0[0], y0[2] * y0[1], -1.0 + y0[2] * y0[2])
    zn = math.sqrt(z0[0] ** 2 + z0[1] ** 2 + z0[2] ** 2)
    z0 = (0.0, -1.0 if y0[1] <= 0 else 1.0, 0.0) if zn < 1e-9 else (z0[0] / zn, z0[1] / zn,
                                                                       z0[2] / zn)
    x0 = (y0[1] * z0[2] - y0[2] * z0[1], y0[2] * z0[0] - y0[0] * z0[2],
          y0[0] * z0[1] - y0[1] * z0[0])

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    # m = pull_frame(e)^T R = Ry(twist) Rx(palmar) Rz(radial); the entries used:
    palmar = math.degrees(math.asin(max(-1.0, min(1.0, -dot(y0, pz)))))      # -m[1,2]
    radial = math.degrees(math.atan2(dot(y0, px), dot(y0, py)))             # m[1,0], m[1,1]
    twist = math.degrees(math.atan2(dot(x0, pz), dot(z0, pz)))              # m[0,2], m[2,2]
    return {"direction": direction, "pull_angle_deg": a, "pull_side_deg": s, "twist_deg": twist,
            "pull_palmar_deg": palmar, "pull_radial_deg": radial}


# ----------------------------------------------------------------------------- spec
@dataclass(frozen=True)
class Case:
    """One atlas case: its inputs, the derived pose, its seed and its identity."""

    index: int
    handle: str
    handle_geometry: tuple              # (width, height, depth, inclination) [m, m, m, rad]
    handle_arg: Any                     # what find_max_force gets: a preset name or a dict
    gravity: bool
    strength: float
    direction: str
    pull_angle_deg: float
    pull_side_deg: float
    twist_deg: float
    pull_palmar_deg: float
    pull_radial_deg: float
    hand_orientation: tuple
    force_direction: tuple
    seed: int
    case_id: str

    def inputs(self) -> dict:
        return {k: getattr(self, k) for k in ("handle", "gravity", "strength", "direction")
                + CONTINUOUS_AXES[:-1]}


@dataclass(frozen=True)
class AtlasSpec:
    name: str
    cases: tuple                         # tuple[Case, ...]
    search: dict                         # resolved SearchSettings fields (workers = 1)
    default_handle: str
    raw: dict                            # the spec as loaded (goes into the file metadata)
    output: str | None = None
    # the config folder the cases are computed with and their rows' config hash names; absolute,
    # so workers in another working directory load the same one (None: each process's default)
    config_dir: str | None = None


def _axis_values(spec_axes: Mapping, key: str, rng=None, samples: int = 0):
    """A grid axis: a list, a single value or {from, to, num} (inclusive linspace); with
    ``samples`` a {min, max} range is drawn uniformly (the caller passes one rng per case)."""
    value = spec_axes.get(key, AXIS_DEFAULTS.get(key))
    if isinstance(value, Mapping):
        if "min" in value and "max" in value:
            if rng is None:
                raise ValueError(f"axes.{key}: a {{min, max}} range needs `samples:` (random cases)")
            return [float(rng.uniform(float(value["min"]), float(value["max"])))]
        if {"from", "to", "num"} <= set(value):
            return [float(v) for v in np.linspace(float(value["from"]), float(value["to"]),
                                                  int(value["num"]))]
        raise ValueError(f"axes.{key}: give a list, {{from, to, num}} or {{min, max}}")
    values = list(value) if isinstance(value, (list, tuple)) else [value]
    if not values:
        raise ValueError(f"axes.{key}: empty")
    return values


def _handle_entries(raw_handles, config_dir) -> list[tuple[str, tuple, Any]]:
    """[(name, geometry tuple, find_max_force handle argument)] of the spec's handles."""
    from .optimiser import handle_geometry  # noqa: PLC0415

    config = simulator_config(config_dir)       # presets of the folder the cases run with
    out = []
    for entry in raw_handles if isinstance(raw_handles, list) else [raw_handles]:
        if isinstance(entry, Mapping):
            if "name" not in entry:
                raise ValueError("axes.handle: a custom handle needs a name")
            # sizes in m, inclination in degrees: the convention of config/handles.yaml
            geom = handle_geometry(dict(entry, inclination=math.radians(
                float(entry.get("inclination", 0.0)))))
            out.append((str(entry["name"]), tuple(geom[k] for k in
                        ("width", "height", "depth", "inclination")), dict(geom)))
            continue
        # a case row names its preset: the default ("") is spelled out
        name = str(entry or config.handles["default"])
        geom = handle_geometry(name, config)
        out.append((name, tuple(geom[k] for k in ("width", "height", "depth", "inclination")), name))
    return out


def _canon(value) -> str:
    if isinstance(value, float):
        return repr(round(value, 9) + 0.0)
    return json.dumps(value, sort_keys=True)


def case_seed(base_seed: int, inputs: Mapping) -> int:
    """Per-case seed: a hash of the base seed and the case's inputs (not of its index)."""
    text = f"{int(base_seed)}|" + "|".join(f"{k}={_canon(inputs[k])}" for k in sorted(inputs))
    return int(hashlib.sha256(text.encode()).hexdigest()[:8], 16) % (2**31 - 2) + 1


def load_spec(spec: str | os.PathLike | Mapping, config_dir=None) -> AtlasSpec:
    """Load and expand an atlas spec (a YAML path or a mapping) into its cases."""
    from .optimiser import SearchSettings  # noqa: PLC0415

    raw = dict(spec) if isinstance(spec, Mapping) else yaml.safe_load(Path(spec).read_text())
    if not isinstance(raw, dict):
        raise ValueError("atlas spec: expected a mapping")
    axes = dict(raw.get("axes") or {})
    unknown = set(axes) - set(CONTINUOUS_AXES) - set(CATEGORICAL_AXES)
    if unknown:
        raise ValueError(f"atlas spec: unknown axes {sorted(unknown)}; known: "
                         f"{list(CATEGORICAL_AXES + CONTINUOUS_AXES)}")
    search = SearchSettings.from_config(config_dir, **dict(raw.get("search") or {}))
    search_dict = {f.name: getattr(search, f.name) for f in fields(search)}
    search_dict["workers"] = 1                 # one thread per case: Dask runs cases in parallel
    search_dict["placement_offset_m"] = list(search_dict["placement_offset_m"])
    # independent CMA-ES runs per case (the search's restarts); the spec's top-level key wins
    search_dict["restarts"] = int(raw.get("restarts", search.restarts))
    if search_dict["restarts"] < 1:
        raise ValueError("atlas spec: restarts must be >= 1")
    base_seed = int(raw.get("seed", 1))
    handles = _handle_entries(axes.get("handle", ""), config_dir)
    samples = int(raw.get("samples", 0) or 0)
    settings_key = hashlib.sha256(json.dumps(search_dict, sort_keys=True).encode()).hexdigest()

    def make(index, handle, gravity, strength, direction, angle, side, twist, palmar, radial):
        name, geom, arg = handle
        if strength in ("config", None):           # the `strength:` of config/joints.yaml
            strength = float(load_yaml("joints.yaml", config_dir).get("strength", 1.0))
        if direction not in ("down", "up"):
            raise ValueError(f"axes.direction: {direction!r} is not 'down' or 'up'")
        if abs(float(angle)) > MAX_PULL_ANGLE_DEG:
            raise ValueError(f"axes.pull_angle_deg: {angle} is beyond ±{MAX_PULL_ANGLE_DEG}")
        if not (float(strength) > 0):
            raise ValueError(f"axes.strength: {strength} must be positive")
        inputs = {"handle": name, "handle_geometry": [float(g) for g in geom],
                  "gravity": bool(gravity), "strength": float(strength), "direction": direction,
                  "pull_angle_deg": float(angle), "pull_side_deg": float(side),
                  "twist_deg": float(twist), "pull_palmar_deg": float(palmar),
                  "pull_radial_deg": float(radial)}
        seed = case_seed(base_seed, inputs)
        quat, e = case_pose(direction, float(angle), float(twist), float(side), float(palmar),
                            float(radial))
        ident = hashlib.sha256(f"{json.dumps(inputs, sort_keys=True)}|{seed}|{settings_key}"
                               .encode()).hexdigest()[:20]
        return Case(index, name, tuple(float(g) for g in geom), arg, bool(gravity), float(strength),
                    direction, float(angle), float(side), float(twist), float(palmar),
                    float(radial), quat, e, seed, ident)

    order = ("gravity", "strength", "direction", "pull_angle_deg", "pull_side_deg", "twist_deg",
             "pull_palmar_deg", "pull_radial_deg")
    cases = []
    if samples:
        for i in range(samples):
            rng = np.random.default_rng([base_seed, i])
            handle = handles[int(rng.integers(len(handles)))]
            vals = [_axis_values(axes, k, rng, samples) for k in order]
            pick = [v[int(rng.integers(len(v)))] if len(v) > 1 else v[0] for v in vals]
            cases.append(make(i, handle, *pick))
    else:
        grids = [_axis_values(axes, k) for k in order]
        for i, (handle, *values) in enumerate(itertools.product(handles, *grids)):
            cases.append(make(i, handle, *values))
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise ValueError("atlas spec: the axes repeat a case (same inputs twice)")
    return AtlasSpec(str(raw.get("name", "atlas")), tuple(cases), search_dict, handles[0][0], raw,
                     raw.get("output"),
                     None if config_dir is None else str(Path(config_dir).resolve()))


# ----------------------------------------------------------------------------- provenance
_CONFIG_HASHES: dict[str, str] = {}


def config_hash(config_dir=None, cached: bool = False) -> str:
    """sha256 over the content of the config files that decide a case's result (every top-level
    *.yaml but the node parameters, the physics certificate's and atlas specs), parsed: comments and layout do not count, so
    documenting a number does not mark an atlas stale. ``cached``: once per process and folder
    (workers: their simulator config is loaded once, too)."""
    root = resolve_config_dir(config_dir)
    if cached and str(root) in _CONFIG_HASHES:
        return _CONFIG_HASHES[str(root)]
    h = hashlib.sha256()
    for path in sorted(root.glob("*.yaml")):
        if path.name in ("hand_grip_node.yaml", "certificate.yaml") or path.name.startswith("atlas"):
            continue
        content = json.dumps(yaml.safe_load(path.read_text()), sort_keys=True)
        h.update(path.name.encode() + b"\0" + content.encode() + b"\0")
    _CONFIG_HASHES[str(root)] = h.hexdigest()
    return _CONFIG_HASHES[str(root)]


def package_versions() -> dict:
    from importlib import metadata  # noqa: PLC0415

    out = {"python": platform.python_version()}
    for name in ("hand-grip-node", "simcore", "numpy", "cma", "dask", "distributed", "pandas",
                 "pyarrow"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


# ----------------------------------------------------------------------------- one case
_SIMULATORS: dict[str, Any] = {}


class SimulatorUnavailable(RuntimeError):
    """The simulator (simcore) or its config cannot be loaded: no case can run."""


def load_simulator(name: str = "simcore"):
    """The simulator ``module``, ``module:attribute`` or ``path/file.py:attribute`` (an attribute
    that is a class is instantiated); cached per process (its config: ``simulator_config``)."""
    if name not in _SIMULATORS:
        module, _, attr = name.rpartition(":") if name.count(":") else (name, "", "")
        if module.endswith(".py"):
            mod_name = "atlas_simulator_" + hashlib.sha256(module.encode()).hexdigest()[:12]
            loader = importlib.util.spec_from_file_location(mod_name, module)
            sim = importlib.util.module_from_spec(loader)
            sys.modules[mod_name] = sim
            loader.loader.exec_module(sim)
        else:
            sim = importlib.import_module(module)
        if attr:
            sim = getattr(sim, attr)
            sim = sim() if isinstance(sim, type) else sim
        if not hasattr(sim, "evaluate"):
            raise RuntimeError(f"simulator {name!r} has no evaluate(): is simcore built? "
                               "(bash scripts/bootstrap.sh)")
        _SIMULATORS[name] = sim
    return _SIMULATORS[name]


def warm_up(simulator: str = "simcore", config_dir=None) -> str:
    """Load the simulator and its config in this process (``client.run(warm_up)`` on workers)."""
    simulator_config(config_dir, load_simulator(simulator))
    return f"{platform.node()}:{os.getpid()}"


def _vec(values, n=None) -> list:
    out = [float(v) for v in (values if values is not None else ())]
    return out if n is None or len(out) == n else (out + [math.nan] * n)[:n]


def _certificate_columns(sim, best, config) -> dict:
    """The published physics-certificate figures of a case's best grip, F_static included (NaN
    without a certificate: a failed case, or a stand-in simulator)."""
    from simcore.certificate import PUBLISHED_FIELDS  # noqa: PLC0415

    fill = getattr(sim, "with_static_force", None)
    certificate = (fill(best, config) if fill is not None and getattr(best, "certificate", None) is not None
                   else None)
    return {name: float(getattr(certificate, name)) if certificate is not None else math.nan
            for name in PUBLISHED_FIELDS}


def run_case(case: Case, search: Mapping, simulator: str = "simcore", config_dir=None) -> dict:
    """Algorithm 2 for one case; returns its table row. Runs on a Dask worker (or in-process)."""
    from .optimiser import SearchSettings, find_max_force  # noqa: PLC0415

    sim = load_simulator(simulator)
    config = simulator_config(config_dir, sim)
    settings = dict(search, strength=case.strength, seed=case.seed)
    settings["placement_offset_m"] = tuple(settings["placement_offset_m"])
    settings["restart_postures"] = tuple(settings.get("restart_postures", ()))
    cpu = [0.0]

    def on_evaluation(request, result, value):
        cpu[0] += float(getattr(result, "cpu_time", 0.0) or 0.0)

    t0 = time.process_time()
    res = find_max_force(case.hand_orientation, case.force_direction, gravity=case.gravity,
                         handle=case.handle_arg, settings=SearchSettings(**settings).validated(),
                         on_evaluation=on_evaluation, config=config, simulator=sim)
    # the run (restart) whose best is the answer
    restart = next((run.index for run in res.restarts
                    if run.best_objective == res.best_objective), 0)
    process_cpu = time.process_time() - t0
    best, req = res.best_result, res.best_request
    row = {k: getattr(case, k) for k in ("index", "case_id", "seed", "handle", "gravity",
                                          "strength", "direction") + CONTINUOUS_AXES[:-1]}
    row["case_index"] = row.pop("index")
    row.update(dict(zip(("handle_width", "handle_height", "handle_depth", "handle_inclination"),
                        case.handle_geometry)))
    row["hand_orientation"] = list(case.hand_orientation)
    row["force_direction"] = list(case.force_direction)
    contacts = []
    for c in (getattr(best, "contacts", None) or []):
        contacts.append({"body": str(c.body), "other": str(getattr(c, "other", "")),
                         "fingertip": bool(c.fingertip), "position": _vec(c.position, 3),
                         "normal": _vec(c.normal, 3), "force": _vec(c.force, 3)})
    row.update({
        "success": bool(res.success), "message": str(res.message),
        "status": int(best.status) if best is not None else -1,
        "status_name": str(getattr(best, "status_name", "")) if best is not None else "NONE",
        "max_force": float(res.max_force),
        "objective": float(res.best_objective) if math.isfinite(res.best_objective) else math.nan,
        "palm_position_init": _vec(getattr(req, "palm_position_init", None), 3),
        "finger_angles_target": _vec(getattr(req, "finger_angles_target", None), len(JOINT_NAMES)),
        "palm_position": _vec(getattr(best, "palm_position", None), 3),
        "finger_angles": _vec(getattr(best, "finger_angles", None), len(JOINT_NAMES)),
        "synergy_coefficients": [float(v) for v in res.best_coefficients],
        "fingertips_in_contact": int(getattr(best, "fingertips_in_contact", 0) or 0),
        "contacts": contacts,
        "steps": int(getattr(best, "steps", 0) or 0),
        "palm_travel": float(getattr(best, "palm_travel", math.nan)),
        "limit_reason": str(getattr(best, "limit_reason", "") or ""),
        **_certificate_columns(sim, best, config),
        "evaluations": int(res.evaluations), "failed_evaluations": int(res.failed_evaluations),
        "generations": int(res.generations), "stop_reason": str(res.stop_reason),
        "restart": int(restart),
        # the answer's own uncertainty (optimiser.SearchResult): independent CMA-ES runs, how
        # many reached max_force within agreement_tolerance, their spread, each run's best
        "restarts": len(res.restarts), "restarts_agreeing": int(res.restarts_agreeing),
        "restart_spread": float(res.restart_spread),
        "agreement_tolerance": float(res.agreement_tolerance),
        "restart_forces": [float(run.max_force) for run in res.restarts],
        "cpu_time": cpu[0] if cpu[0] > 0 else process_cpu,
        "wall_time": float(res.wall_time),
        "config_hash": config_hash(config_dir, cached=True),
        "worker": f"{platform.node()}:{os.getpid()}",
    })
    return row


# ----------------------------------------------------------------------------- storage
def schema():
    import pyarrow as pa  # noqa: PLC0415
    from simcore.certificate import PUBLISHED_FIELDS  # noqa: PLC0415

    f64, lst = pa.float64(), pa.list_(pa.float64())
    contact = pa.struct([("body", pa.string()), ("other", pa.string()), ("fingertip", pa.bool_()),
                         ("position", lst), ("normal", lst), ("force", lst)])
    cols = [("case_index", pa.int64()), ("case_id", pa.string()), ("seed", pa.int64()),
            ("handle", pa.string()), ("handle_width", f64), ("handle_height", f64),
            ("handle_depth", f64), ("handle_inclination", f64), ("gravity", pa.bool_()),
            ("strength", f64), ("direction", pa.string())]
    cols += [(k, f64) for k in CONTINUOUS_AXES[:-1]]
    cols += [("hand_orientation", lst), ("force_direction", lst), ("success", pa.bool_()),
             ("message", pa.string()), ("status", pa.int64()), ("status_name", pa.string()),
             ("max_force", f64), ("objective", f64), ("palm_position_init", lst),
             ("finger_angles_target", lst), ("palm_position", lst), ("finger_angles", lst),
             ("synergy_coefficients", lst), ("fingertips_in_contact", pa.int64()),
             ("contacts", pa.list_(contact)), ("steps", pa.int64()), ("palm_travel", f64),
             ("limit_reason", pa.string())]
    cols += [(k, f64) for k in PUBLISHED_FIELDS]      # the best grip's physics certificate
    cols += [("evaluations", pa.int64()),
             ("failed_evaluations", pa.int64()), ("generations", pa.int64()),
             ("stop_reason", pa.string()), ("restart", pa.int64()), ("restarts", pa.int64()),
             ("restarts_agreeing", pa.int64()), ("restart_spread", f64),
             ("agreement_tolerance", f64), ("restart_forces", lst), ("cpu_time", f64),
             ("wall_time", f64),
             ("config_hash", pa.string()), ("worker", pa.string())]
    return pa.schema(cols)


def _atomic_write(table, path: Path) -> None:
    import pyarrow.parquet as pq  # noqa: PLC0415

    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def write_part(row: Mapping, out: Path) -> Path:
    """One finished case, written atomically into ``<out>.parts/<case_id>.parquet``."""
    import pyarrow as pa  # noqa: PLC0415

    folder = parts_dir(out)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{row['case_id']}.parquet"
    _atomic_write(pa.Table.from_pylist([dict(row)], schema=schema()), path)
    return path


def read_rows(path: Path) -> list[dict]:
    import pyarrow.parquet as pq  # noqa: PLC0415

    return pq.read_table(path).to_pylist()


def read_metadata(path: str | os.PathLike) -> dict:
    """The provenance stored in an atlas file (spec, config hash, package versions, ...)."""
    import pyarrow.parquet as pq  # noqa: PLC0415

    meta = pq.read_schema(path).metadata or {}
    if METADATA_KEY not in meta:
        raise ValueError(f"{path}: not a hand-grip atlas (no {METADATA_KEY.decode()} metadata)")
    return json.loads(meta[METADATA_KEY])


def finished_rows(out: Path, expected_hash: str | None = None) -> tuple[dict, list[str]]:
    """{case_id: row} already computed (final file + part files) and notes on rows ignored."""
    rows, notes = {}, []
    sources = [out] if out.exists() else []
    folder = parts_dir(out)
    if folder.is_dir():
        sources += sorted(p for p in folder.glob("*.parquet") if not p.name.startswith(".tmp-"))
    for src in sources:
        try:
            for row in read_rows(src):
                if expected_hash and row.get("config_hash") != expected_hash:
                    notes.append(f"{src.name}: case {row['case_id']} was computed with another "
                                 "config; recomputing it")
                    continue
                rows[row["case_id"]] = row
        except Exception as exc:  # a torn part file (killed mid-write) is recomputed
            notes.append(f"{src}: unreadable ({exc}); recomputing its cases")
    return rows, notes


def write_atlas(rows: Iterable[Mapping], out: str | os.PathLike, metadata: Mapping) -> Path:
    """The atlas file: rows sorted by case index, provenance under the ``hand_grip_atlas`` key."""
    import pyarrow as pa  # noqa: PLC0415

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = sorted((dict(r) for r in rows), key=lambda r: r["case_index"])
    table = pa.Table.from_pylist(rows, schema=schema())
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(dict(metadata, format=FORMAT), sort_keys=True, default=str)
    _atomic_write(table.replace_schema_metadata(meta), out)
    return out


# ----------------------------------------------------------------------------- sweep
@dataclass
class SweepReport:
    total: int
    skipped: int                 # already done before this run
    computed: int                # finished in this run
    failures: int                # cases whose search found no successful grip (all rows)
    errors: list                 # [(case_id, text)] cases that raised (not written; rerun retries)
    output: Path | None
    wall_time: float
    notes: list

    def as_dict(self) -> dict:
        d = asdict(self)
        d["output"] = str(self.output) if self.output else None
        return d


def _progress(total: int, initial: int, enabled: bool):
    from tqdm import tqdm  # noqa: PLC0415

    return tqdm(total=total, initial=initial, unit="case", desc="atlas", disable=not enabled,
                dynamic_ncols=True, file=sys.stderr)


def sweep(spec: AtlasSpec | str | os.PathLike | Mapping, out: str | os.PathLike, *,
          workers: int = 0, scheduler: str | None = None, serial: bool = False,
          simulator: str = "simcore", progress: bool = True, config_dir=None,
          max_cases: int | None = None,
          on_case: Callable[[dict], None] | None = None) -> SweepReport:
    """Run (or resume) an atlas sweep; returns what happened.

    ``serial``: in this process, no Dask. Otherwise ``scheduler`` (``tcp://HOST:PORT``) or a
    ``LocalCluster`` of ``workers`` processes (0 = cores) with one thread each, bound to
    127.0.0.1. ``max_cases`` stops after computing that many (for tests and trial runs; the
    merged file is then not written).
    """
    t0 = time.monotonic()
    if not isinstance(spec, AtlasSpec):
        spec = load_spec(spec, config_dir)
    elif config_dir is not None and str(Path(config_dir).resolve()) != spec.config_dir:
        raise ValueError(f"sweep: config_dir {config_dir} is not the spec's ({spec.config_dir})")
    # the spec's folder throughout: the hash checked here is the one the cases' rows carry
    config_dir = spec.config_dir
    out = Path(out)
    local_hash = config_hash(config_dir)
    done, notes = finished_rows(out, local_hash)
    wanted = {c.case_id for c in spec.cases}
    todo = [c for c in spec.cases if c.case_id not in done]
    skipped = len(spec.cases) - len(todo)
    if max_cases is not None:
        todo = todo[:max(0, int(max_cases))]
    computed = 0
    failures = sum(1 for cid, r in done.items() if cid in wanted and not r["success"])
    errors: list = []
    hashes = {r["config_hash"] for cid, r in done.items() if cid in wanted}
    bar = _progress(len(spec.cases), skipped, progress)
    bar.set_postfix(failures=failures)

    def finish(row):
        nonlocal failures, computed
        computed += 1
        write_part(row, out)
        done[row["case_id"]] = row
        hashes.add(row["config_hash"])
        failures += 0 if row["success"] else 1
        bar.set_postfix(failures=failures)
        bar.update(1)
        if on_case is not None:
            on_case(row)

    try:
        if serial or not todo:
            if todo:
                try:
                    warm_up(simulator, config_dir)
                except Exception as exc:  # noqa: BLE001
                    raise SimulatorUnavailable(f"cannot load simulator {simulator!r}: "
                                               f"{type(exc).__name__}: {exc}") from exc
            for case in todo:
                try:
                    finish(run_case(case, spec.search, simulator, config_dir))
                except Exception as exc:  # noqa: BLE001 - reported, the rest goes on
                    errors.append((case.case_id, f"{type(exc).__name__}: {exc}"))
        else:
            _dask_sweep(todo, spec, simulator, workers, scheduler, finish, errors)
    finally:
        bar.close()
    if len(hashes) > 1:
        notes.append(f"cases were computed with {len(hashes)} different configs: {sorted(hashes)}")
    complete = all(c.case_id in done for c in spec.cases)
    output = None
    if complete and not computed and not parts_dir(out).is_dir() and out.exists() and \
            [r["case_id"] for r in read_rows(out)] == [c.case_id for c in spec.cases]:
        output = out                           # already complete: leave the file as it is
    elif complete:
        rows = [done[c.case_id] for c in spec.cases]
        for c, r in zip(spec.cases, rows):
            r["case_index"] = c.index          # a reused row takes this spec's numbering
        metadata = {"name": spec.name, "spec": spec.raw, "search": spec.search,
                    "default_handle": spec.default_handle,
                    "config_hash": sorted(hashes)[0] if len(hashes) == 1 else sorted(hashes),
                    "package_versions": package_versions(), "simulator": simulator,
                    "cases": len(rows), "failures": sum(1 for r in rows if not r["success"]),
                    "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        output = write_atlas(rows, out, metadata)
        folder = parts_dir(out)
        if folder.is_dir():
            for p in folder.iterdir():
                p.unlink()
            folder.rmdir()
    return SweepReport(len(spec.cases), skipped, computed, failures, errors, output,
                       time.monotonic() - t0, notes)


def local_cluster(workers: int):
    """A LocalCluster of ``workers`` processes with one thread each, on 127.0.0.1 only."""
    import logging  # noqa: PLC0415

    from distributed import LocalCluster  # noqa: PLC0415

    # No dashboard; the scheduler's own small HTTP server (health/metrics routes, always on)
    # goes to a free port on 127.0.0.1 instead of 8787, so several clusters never collide.
    # The sweep reports failed cases itself: the workers' own logs are kept to critical ones.
    return LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1, processes=True,
                        host="127.0.0.1", dashboard_address=None, silence_logs=logging.CRITICAL,
                        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})


def _dask_sweep(todo, spec, simulator, workers, scheduler, finish, errors):
    from distributed import Client, as_completed  # noqa: PLC0415

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = local_cluster(workers or os.cpu_count() or 1)
        client = Client(cluster)
    try:
        try:        # fail fast, once, when the workers cannot load the simulator or its config
            client.run(warm_up, simulator, spec.config_dir)
        except Exception as exc:  # noqa: BLE001
            raise SimulatorUnavailable(f"the Dask workers cannot load simulator {simulator!r}: "
                                       f"{type(exc).__name__}: {exc}") from exc
        futures = {}
        for i, case in enumerate(todo):
            fut = client.submit(run_case, case, spec.search, simulator, spec.config_dir,
                                key=f"atlas-{case.case_id}", pure=False, priority=-i)
            futures[fut] = case
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # noqa: BLE001 - a crashed case; the rest goes on
                errors.append((case.case_id, f"{type(exc).__name__}: {exc}"))
                continue
            finish(row)
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ----------------------------------------------------------------------------- CLI
def add_parser(subparsers) -> argparse.ArgumentParser:
    """Mount ``atlas`` on an argparse subparsers object (``hand-grip atlas``)."""
    p = subparsers.add_parser(
        "atlas", help="sweep an atlas spec with Algorithm 2 on Dask (resumable, Parquet out)",
        description="Run Algorithm 2 for every case of an atlas spec (YAML) on Dask and write one "
                    "Parquet row per case. Rerunning the same command after an interruption "
                    "computes only the missing cases.")
    add_arguments(p)
    p.set_defaults(func=run)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="atlas spec (YAML), e.g. config/atlas_default.yaml")
    p.add_argument("--out", help="Parquet file to write (default: the spec's `output:`)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=0,
                       help="LocalCluster worker processes, one thread each (default: cores)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="use an existing Dask scheduler instead of a LocalCluster")
    where.add_argument("--serial", action="store_true",
                       help="run the cases one by one in this process (no Dask)")
    p.add_argument("--list", action="store_true", help="print the cases (JSON lines) and exit")
    p.add_argument("--max-cases", type=int, default=None,
                   help="compute at most this many missing cases, then stop (a trial run)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--simulator", default="simcore", help=argparse.SUPPRESS)


def run(args: argparse.Namespace) -> int:
    try:
        spec = load_spec(args.spec)
    except (OSError, ValueError, KeyError) as exc:
        print(f"hand-grip atlas: {args.spec}: {exc}", file=sys.stderr)
        return 2
    if args.list:
        for c in spec.cases:
            print(json.dumps({"index": c.index, "case_id": c.case_id, "seed": c.seed,
                              **c.inputs()}))
        return 0
    out = args.out or spec.output
    if not out:
        print("hand-grip atlas: give --out (the spec has no `output:`)", file=sys.stderr)
        return 2
    try:
        report = sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                       serial=args.serial, simulator=args.simulator,
                       progress=not args.no_progress, max_cases=args.max_cases)
    except SimulatorUnavailable as exc:
        print(f"hand-grip atlas: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        kept = len(list(parts_dir(Path(out)).glob("*.parquet"))) if parts_dir(Path(out)).is_dir() else 0
        print(f"\natlas: interrupted; {kept} finished cases kept in {parts_dir(Path(out))}; "
              "rerun the same command to compute the rest", file=sys.stderr)
        return 130
    for note in report.notes:
        print(f"note: {note}", file=sys.stderr)
    for case_id, text in report.errors:
        print(f"error: case {case_id}: {text}", file=sys.stderr)
    where = report.output or f"{parts_dir(Path(out))} (incomplete: rerun to finish)"
    print(f"atlas: {report.total} cases, {report.skipped} already done, {report.computed} "
          f"computed, {report.failures} without a grip, {len(report.errors)} errors "
          f"in {report.wall_time:.1f} s -> {where}")
    return 1 if report.errors else 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hand-grip atlas", description=__doc__.split("\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    # through the package module, so Dask pickles run_case and Case by reference, not __main__
    from hand_grip_node.atlas import main as _main

    sys.exit(_main())
