"""Algorithm 2: CMA-ES (pycma, ask/tell) over Algorithm 1 (``simcore.evaluate``).

x = [palm offset (3, in units of ``palm_step_m`` around the placement rule),
     7 normalised synergy coefficients]. Each x becomes an ``EvaluationRequest``
(r_init = placement + offset, theta_init = synergy angles); the population is evaluated in
parallel threads (simcore releases the GIL) and the results are assigned by index, so a search
depends only on its seed, never on the number of workers. The fitness is Eq. 2
(:mod:`hand_grip_node.objective`). The best evaluation (smallest f) is returned with all its
outputs. No ROS in here.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .objective import STATUS_OK, Objective
from .synergies import PostureSynergies, load_yaml, resolve_config_dir

N_PALM = 3


# ----------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class SearchSettings:
    """CMA-ES settings; defaults are the ``search:`` section of ``config/optimiser.yaml``."""

    max_evaluations: int = 200
    population_size: int = 10
    seed: int = 1
    workers: int = 0                 # 0 = os.cpu_count()
    parallel: str = "threads"        # "threads" (simcore releases the GIL) or "processes"
    stage2: str = "fast"
    sigma0: float = 0.5
    palm_step_m: float = 0.01
    palm_bound_m: float = 0.03
    coefficient_bound: float = 2.5
    tolfun: float = 0.1
    tolx: float = 1e-3
    tolstagnation_generations: int = 30
    strength: float | None = None    # None = the strength of config/joints.yaml
    initial_posture: str | None = "full_crimp"   # CMA-ES start posture (None: the database mean)
    placement_probe_step_m: float = 0.005    # start penetrating? step the palm out of the wall ...
    placement_probe_steps: int = 8           # ... at most this many times
    tolflatfitness: int = 10                 # generations of flat fitness (all failures) tolerated
    placement_offset_m: tuple[float, float, float] = (0.0, -0.0908, -0.020)

    @classmethod
    def from_config(cls, config_dir=None, **overrides) -> "SearchSettings":
        """Defaults from ``optimiser.yaml``; keyword overrides win (None values are ignored)."""
        data = load_yaml("optimiser.yaml", config_dir)
        values: dict[str, Any] = dict(data.get("search", {}))
        offset = data.get("placement", {}).get("offset_palm_frame_m")
        if offset is not None:
            values["placement_offset_m"] = tuple(float(v) for v in offset)
        probe = data.get("placement_probe", {})
        if "step_m" in probe:
            values["placement_probe_step_m"] = float(probe["step_m"])
        if "max_steps" in probe:
            values["placement_probe_steps"] = int(probe["max_steps"])
        values.update({k: v for k, v in overrides.items() if v is not None})
        names = {f.name for f in fields(cls)}
        unknown = set(values) - names
        if unknown:
            raise ValueError(f"unknown search settings: {sorted(unknown)}")
        return cls(**values).validated()

    def validated(self) -> "SearchSettings":
        if int(self.max_evaluations) < 1:
            raise ValueError("max_evaluations must be >= 1")
        if int(self.population_size) < 2:
            raise ValueError("population_size must be >= 2")
        if int(self.workers) < 0:
            raise ValueError("workers must be >= 0")
        if self.parallel not in ("threads", "processes"):
            raise ValueError("parallel must be 'threads' or 'processes'")
        if self.stage2 not in ("fast", "ramp"):
            raise ValueError("stage2 must be 'fast' or 'ramp'")
        for name in ("sigma0", "palm_step_m", "palm_bound_m", "coefficient_bound"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} must be a positive number")
        if self.strength is not None and not (math.isfinite(self.strength) and self.strength > 0):
            raise ValueError("strength must be a positive number")
        return replace(self, max_evaluations=int(self.max_evaluations),
                       population_size=int(self.population_size), seed=int(self.seed),
                       workers=int(self.workers))

    @property
    def worker_count(self) -> int:
        return self.workers if self.workers > 0 else (os.cpu_count() or 1)


@dataclass(frozen=True)
class SearchProgress:
    """Reported once per CMA-ES generation."""

    generation: int
    evaluations: int
    max_evaluations: int
    best_force: float          # F_max of the best evaluation so far (0.0 while none succeeded)
    best_objective: float
    sigma: float


@dataclass
class SearchResult:
    """Outcome of Algorithm 2: the evaluation with the smallest objective, with all its outputs."""

    success: bool
    message: str
    max_force: float
    best_request: Any          # simcore.EvaluationRequest of the best evaluation (None if none ran)
    best_result: Any           # its simcore result
    best_objective: float
    evaluations: int
    failed_evaluations: int
    generations: int
    canceled: bool
    wall_time: float
    best_coefficients: tuple[float, ...] = ()   # the 7 synergy coefficients of the best x
    palm_position_start: tuple[float, ...] = ()  # placement-rule r_init (the CMA-ES mean at start)
    stop_reason: str = ""
    extra: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- geometry
def quaternion_matrix(q: Sequence[float]) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w); normalises it; raises on zero/non-finite."""
    q = np.asarray(q, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise ValueError("hand_orientation must be 4 finite numbers (x, y, z, w)")
    n = float(np.linalg.norm(q))
    if n < 1e-9:
        raise ValueError("hand_orientation is a zero quaternion")
    x, y, z, w = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quaternion(m: np.ndarray) -> tuple:
    """Quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd: the largest of 4 terms)."""
    m = np.asarray(m, dtype=float)
    terms = [1.0 + m[0, 0] - m[1, 1] - m[2, 2], 1.0 - m[0, 0] + m[1, 1] - m[2, 2],
             1.0 - m[0, 0] - m[1, 1] + m[2, 2], 1.0 + m[0, 0] + m[1, 1] + m[2, 2]]
    k = int(np.argmax(terms))
    half = 0.5 * math.sqrt(terms[k])
    skew = (m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])    # 4 w (x, y, z)
    sym = {(0, 1): m[0, 1] + m[1, 0], (0, 2): m[0, 2] + m[2, 0], (1, 2): m[1, 2] + m[2, 1]}
    q = [0.0, 0.0, 0.0, 0.0]
    q[k] = half
    for j in range(4):
        if j == k:
            continue
        if k == 3:
            q[j] = skew[j] / (4.0 * half)
        elif j == 3:
            q[j] = skew[k] / (4.0 * half)
        else:
            q[j] = sym[(min(j, k), max(j, k))] / (4.0 * half)
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return tuple(float(v) for v in q)


def effective_force_direction(hand_orientation, force_direction) -> np.ndarray:
    """e_force as a unit vector; all-zero means -y_palm ("along the palm, pulling")."""
    e = np.asarray(force_direction, dtype=float)
    if e.shape != (3,) or not np.all(np.isfinite(e)):
        raise ValueError("force_direction must be 3 finite numbers")
    n = float(np.linalg.norm(e))
    if n == 0.0:
        return -quaternion_matrix(hand_orientation)[:, 1]
    return e / n


def simcore_handle(handle):
    """A request's handle as simcore takes it: a mapping of sizes as it is, a preset name, or
    None for the default preset, which callers also spell "" or "preset" (the CLI default)."""
    if isinstance(handle, Mapping):
        return handle
    return None if handle in (None, "", "preset") else str(handle)


def handle_geometry(handle, config=None) -> dict:
    """{width, height, depth, inclination (rad)} of a request's handle.

    A mapping is taken as it is (request convention: metres, radians); a preset name (or the
    default, see :func:`simcore_handle`) is looked up by the simcore config's
    ``handle_geometry``; a stand-in config without one (or None) means the default folder's.
    """
    handle = simcore_handle(handle)
    if isinstance(handle, Mapping):
        return {"width": float(handle["width"]), "height": float(handle["height"]),
                "depth": float(handle["depth"]), "inclination": float(handle.get("inclination", 0.0))}
    if not hasattr(config, "handle_geometry"):
        config = simulator_config()
    return dict(config.handle_geometry(handle))


def grip_point(handle: Mapping[str, float], pull_up: bool) -> np.ndarray:
    """Centre of the handle's outer edge that the fingers wrap (wall frame).

    The handle is a cuboid on the wall at the origin (x across its width, y up its height,
    z out by its depth), rotated about x by ``inclination`` (positive: top face down and away
    from the wall). The outer top edge for a pull down, the outer bottom edge for a pull up.
    """
    y = -0.5 * handle["height"] if pull_up else 0.5 * handle["height"]
    z = handle["depth"]
    a = handle["inclination"]
    return np.array([0.0, y * math.cos(a) - z * math.sin(a), y * math.sin(a) + z * math.cos(a)])


def initial_palm_position(hand_orientation, force_direction=(0.0, 0.0, 0.0), handle=None,
                          offset=None, config=None) -> np.ndarray:
    """The placement rule: the CMA-ES start for r_init.

    palm centre = grip_point(handle, pull up?) + R(hand_orientation) @ offset, with ``offset``
    in the palm frame (``placement.offset_palm_frame_m`` of optimiser.yaml by default).
    """
    if offset is None:
        offset = SearchSettings.from_config().placement_offset_m
    rot = quaternion_matrix(hand_orientation)
    e = effective_force_direction(hand_orientation, force_direction)
    geom = handle_geometry(handle, config)
    return grip_point(geom, pull_up=bool(e[1] > 0.0)) + rot @ np.asarray(offset, dtype=float)


# ----------------------------------------------------------------------------- search
_CONFIGS: dict = {}


def simulator_config(config_dir=None, simulator=None):
    """The simulator's config of a config folder, loaded once per process.

    Every case of a sweep or a reproduction needs the same config, and building it re-reads and
    re-validates the YAML. Keyed by the simulator and the resolved folder path, so a relative
    and an absolute name of one folder share an entry and another folder gets its own (tests
    that write a config do so in a folder of their own).
    """
    sim = _load_simulator(simulator)
    root = resolve_config_dir(config_dir).resolve()
    key = (sim, str(root))
    if key not in _CONFIGS:
        _CONFIGS[key] = sim.load_config(root)
    return _CONFIGS[key]


def _process_evaluate(request, config_dir):
    return _load_simulator(None).evaluate(request, simulator_config(config_dir))


def _make_pool(settings, sim, config):
    """The executor of one search: threads, or (real simcore only) spawned processes that load
    the config from the same directory (``config.directory``)."""
    workers = min(settings.worker_count, settings.population_size)
    if settings.parallel == "processes" and workers > 1 and hasattr(config, "directory"):
        import multiprocessing  # noqa: PLC0415
        from concurrent.futures import ProcessPoolExecutor  # noqa: PLC0415

        return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=simulator_config, initargs=(str(config.directory),)), True
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="grip-eval"), False


def _load_simulator(simulator):
    if simulator is not None:
        return simulator
    import simcore  # noqa: PLC0415 - imported lazily so the pure-Python parts work without it

    return simcore


class _Search:
    """One run of Algorithm 2 (kept in an object so find_max_force stays readable)."""

    def __init__(self, sim, config, settings, synergies, objective, base_request, palm0):
        self.sim, self.config, self.settings = sim, config, settings
        self.synergies, self.objective = synergies, objective
        self.base_request, self.palm0 = base_request, palm0
        n_c = synergies.n_components
        bound = np.r_[np.full(N_PALM, settings.palm_bound_m / settings.palm_step_m),
                      np.full(n_c, settings.coefficient_bound)]
        self.lower, self.upper = -bound, bound
        self.best_x = None
        self.best_request = self.best_result = None
        self.best_objective = math.inf
        self.evaluations = self.failed = 0

    def request_of(self, x: np.ndarray):
        palm = self.palm0 + np.asarray(x[:N_PALM]) * self.settings.palm_step_m
        angles = self.synergies.angles(np.asarray(x[N_PALM:]))
        kwargs = dict(self.base_request)
        kwargs["palm_position_init"] = tuple(float(v) for v in palm)
        kwargs["finger_angles_target"] = [float(v) for v in angles]
        return self.sim.EvaluationRequest(**kwargs)

    def record(self, x, request, result, value, on_evaluation):
        self.evaluations += 1
        if int(result.status) != STATUS_OK:
            self.failed += 1
        if on_evaluation is not None:
            on_evaluation(request, result, value)
        if value < self.best_objective:
            self.best_objective = value
            self.best_x = np.array(x, dtype=float)
            self.best_request, self.best_result = request, result

    @property
    def best_force(self) -> float:
        ok = self.best_result is not None and int(self.best_result.status) == STATUS_OK
        return float(self.best_result.max_force) if ok else 0.0


def find_max_force(hand_orientation, force_direction=(0.0, 0.0, 0.0), gravity: bool = False,
                   handle=None, settings: SearchSettings | None = None,
                   on_generation: Callable[[SearchProgress], None] | None = None,
                   on_evaluation: Callable[[Any, Any, float], None] | None = None,
                   should_stop: Callable[[], bool] | None = None, config=None,
                   simulator=None, palm_position_start=None) -> SearchResult:
    """Algorithm 2: the maximum force for a hand orientation and pull direction, with its grip.

    ``on_evaluation(request, result, objective)`` is called for every evaluation in a
    deterministic order (generation, then index in the population), from the calling thread;
    ``on_generation(SearchProgress)`` after every generation; ``should_stop()`` is polled before
    each evaluation starts and between generations: when it returns True the search ends and
    returns the best so far with ``canceled=True``. ``simulator`` defaults to the simcore module
    (anything with ``EvaluationRequest``, ``evaluate`` and ``load_config``); ``config`` is its
    configuration (None: :func:`simulator_config` of the default folder).
    ``palm_position_start`` overrides the placement rule (and skips the placement probe).

    The start x0 = (placement rule, ``initial_posture``) is evaluated first (the placement probe:
    moved out of the wall while it fails before its first step), then joins the first generation.
    Every evaluation, probes included, counts against ``max_evaluations``.
    """
    import cma  # noqa: PLC0415

    t_start = time.monotonic()
    settings = (settings or SearchSettings.from_config()).validated()
    sim = _load_simulator(simulator)
    if config is None:
        config = simulator_config(None, sim)
    hand_orientation = tuple(float(v) for v in hand_orientation)
    effective_force_direction(hand_orientation, force_direction)   # validates both
    force_direction = tuple(float(v) for v in force_direction)    # all-zero stays: simcore's -y_palm
    handle = simcore_handle(handle)
    if palm_position_start is None:
        palm0 = initial_palm_position(hand_orientation, force_direction, handle,
                                      settings.placement_offset_m, config)
    else:
        palm0 = np.asarray(palm_position_start, dtype=float)
    base_request = dict(hand_orientation=hand_orientation, force_direction=force_direction,
                        gravity=bool(gravity), handle=handle, strength=settings.strength,
                        stage2=settings.stage2, trajectory_every=0)
    # postures and objective from the same folder as the simulator's config (stand-ins have none)
    config_dir = getattr(config, "directory", None)
    search = _Search(sim, config, settings, PostureSynergies.from_config(config_dir),
                     Objective.from_config(config_dir), base_request, palm0)

    n_dim = N_PALM + search.synergies.n_components
    x0 = np.zeros(n_dim)
    if settings.initial_posture:
        if settings.initial_posture not in search.synergies.posture_names:
            raise ValueError(f"initial_posture: unknown posture {settings.initial_posture!r}")
        start = search.synergies.coefficients_of(search.synergies.posture(settings.initial_posture))
        x0[N_PALM:] = np.clip(start, 0.9 * search.lower[N_PALM:], 0.9 * search.upper[N_PALM:])
    # placement probe: a start whose straight fingers or palm penetrate the handle or wall fails
    # before its first step (steps == 0) and gives CMA-ES a flat, all-failing first generation;
    # move the start out of the wall (+z) until the start itself simulates.
    if palm_position_start is None:
        for _ in range(min(settings.placement_probe_steps, settings.max_evaluations)):
            request = search.request_of(x0)
            result = sim.evaluate(request, config)
            search.record(x0, request, result, search.objective.value(request.palm_position_init, result),
                          on_evaluation)
            if int(result.status) == STATUS_OK or int(getattr(result, "steps", 1)) > 0:
                break
            search.palm0 = search.palm0 + np.array([0.0, 0.0, settings.placement_probe_step_m])
        palm0 = search.palm0
    rng = np.random.default_rng(settings.seed)
    options = {
        "popsize": settings.population_size,
        "bounds": [list(search.lower), list(search.upper)],
        "maxfevals": settings.max_evaluations,
        "tolfun": settings.tolfun,
        "tolx": settings.tolx,
        "tolstagnation": settings.tolstagnation_generations,
        "tolflatfitness": settings.tolflatfitness,
        # our own generator instead of numpy's global one: reproducible and thread-safe
        "randn": lambda *shape: rng.standard_normal(shape),
        "verbose": -9, "verb_log": 0, "verb_disp": 0,
    }
    es = cma.CMAEvolutionStrategy(x0, settings.sigma0, options)

    stop = should_stop or (lambda: False)
    canceled = False
    generations = 0
    stop_reason = ""

    pool, in_processes = _make_pool(settings, sim, config)

    def run_one(x):
        if stop():
            return None
        request = search.request_of(x)
        return request, sim.evaluate(request, config)

    def run_batch(batch):
        if not in_processes:
            return list(pool.map(run_one, batch))   # results assigned by index
        outcomes, futures = [], []
        for x in batch:
            if stop():
                break
            request = search.request_of(x)
            futures.append((request, pool.submit(_process_evaluate, request, str(config.directory))))
        outcomes = [(request, fut.result()) for request, fut in futures]
        return outcomes + [None] * (len(batch) - len(outcomes))

    with pool:
        while True:
            remaining = settings.max_evaluations - search.evaluations
            if remaining <= 0:
                stop_reason = "max_evaluations"
                break
            if es.stop():
                stop_reason = ",".join(sorted(es.stop()))
                break
            if stop():
                canceled = True
                break
            if generations == 0:
                # the start (placement rule + initial posture) joins the first generation, so
                # CMA-ES ranks the known-good region even if the random samples around it fail
                es.inject([x0], force=True)
            xs = es.ask()
            batch = xs[:remaining]
            outcomes = run_batch(batch)
            values = []
            for x, outcome in zip(batch, outcomes):
                if outcome is None:
                    canceled = True
                    continue
                request, result = outcome
                value = search.objective.value(request.palm_position_init, result)
                values.append(value)
                search.record(x, request, result, value, on_evaluation)
            generations += 1
            if not canceled and len(batch) == len(xs):
                es.tell(xs, values)
            if on_generation is not None:
                on_generation(SearchProgress(generations, search.evaluations, settings.max_evaluations,
                                             search.best_force, search.best_objective, float(es.sigma)))
            if canceled:
                break

    wall = time.monotonic() - t_start
    best = search.best_result
    success = best is not None and int(best.status) == STATUS_OK
    if canceled:
        stop_reason = "canceled"
    if success:
        message = (f"{'canceled: ' if canceled else ''}best F_max {best.max_force:.1f} N with "
                   f"{int(best.fingertips_in_contact)} fingertips after {search.evaluations} evaluations "
                   f"({search.failed} failed; stop: {stop_reason})")
    elif best is None:
        message = "canceled before any evaluation" if canceled else "no evaluation ran"
    else:
        message = (f"{'canceled: ' if canceled else ''}no successful evaluation in "
                   f"{search.evaluations}; best failure: {best.status_name}: {best.status_message}")
    coeffs = tuple(float(v) for v in search.best_x[N_PALM:]) if search.best_x is not None else ()
    return SearchResult(
        success=success, message=message, max_force=float(best.max_force) if success else 0.0,
        best_request=search.best_request, best_result=best,
        best_objective=float(search.best_objective), evaluations=search.evaluations,
        failed_evaluations=search.failed, generations=generations, canceled=canceled,
        wall_time=wall, best_coefficients=coeffs,
        palm_position_start=tuple(float(v) for v in palm0), stop_reason=stop_reason)
