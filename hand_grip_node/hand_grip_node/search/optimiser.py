"""Algorithm 2: CMA-ES (pycma, ask/tell) over Algorithm 1 (``simcore.evaluate``).

x = [palm offset (3, in units of ``palm_step_m`` around the placement rule),
     7 normalised synergy coefficients]. Each x becomes an ``EvaluationRequest``
(r_init = placement + offset, theta_init = synergy angles); the population is evaluated in
parallel threads (simcore releases the GIL) and the results are assigned by index, so a search
depends only on its seed, never on the number of workers. The fitness is Eq. 2
(:mod:`hand_grip_node.search.objective`). No ROS in here.

Issue 11 (a reproducible maximum): one search is ``restarts`` independent CMA-ES runs, one after
the other, each a visible ask -> evaluate -> tell loop from its own start posture with its own
random stream, sharing the budget. F_max is chaotic in the start at the 10 um scale, so the
``verify_top`` best candidates of each run are re-simulated ``replicas - 1`` times from jittered
starts and count with their median objective; only verified grips can become the answer,
which is the median replica's evaluation with all its outputs (where no grip is found, the best
failure is the answer: it ranks below every grip and says why). The result states its own
uncertainty: how many runs reached the answer within ``agreement_tolerance``, their spread, and
each run's best (``SearchResult.restarts``). Settings and the measurements behind them:
``config/optimiser.yaml``; the seed/budget/time figures: ``hand_grip_node/bench/bench_search.py``.
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, Sequence

# cma with the module, not on a search's first generation: pycma's import takes ~2 s, which left
# a goal's first FindMaxForce feedback 2 s late (issue 11: feedback at least once per second)
import cma
import numpy as np

from ..core.config import load_simulator as _load_simulator
from ..core.config import exact_keys, load_yaml, section, simulator_config
from ..core.geometry import effective_force_direction, quaternion_matrix
from ..core.handles import grip_point, handle_geometry, simcore_handle
from .objective import STATUS_OK, Objective
from .synergies import PostureSynergies

N_PALM = 3


# ----------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class SearchSettings:
    """CMA-ES settings. No value of its own: :meth:`from_config` reads every field from
    ``config/optimiser.yaml`` (sections ``search``, ``placement``, ``placement_probe``)."""

    max_evaluations: int
    population_size: int
    seed: int
    workers: int                     # 0 = os.cpu_count()
    parallel: str                    # "threads" (simcore releases the GIL) or "processes"
    stage2: str
    sigma0: float
    palm_step_m: float
    palm_bound_m: float
    coefficient_bound: float
    tolfun: float
    tolx: float
    tolstagnation_generations: int
    initial_posture: str | None      # CMA-ES start posture (None: the database mean)
    placement_probe_step_m: float    # start penetrating? step the palm out of the wall ...
    placement_probe_steps: int       # ... at most this many times
    scan_palm_y_m: tuple[float, ...]   # start does not hold? palm offsets (palm frame y) ...
    scan_palm_z_m: tuple[float, ...]   # ... and z tried as starts ...
    scan_postures: tuple[str, ...]     # ... with these postures besides the initial one
    tolflatfitness: int              # generations of flat fitness (all failures) tolerated
    placement_offset_m: tuple[float, float, float]
    restarts: int                    # independent CMA-ES runs, one after the other (0: until the budget is spent)
    run_stagnation_generations: int  # a run ends after this many generations without a better best (0: off)
    restart_postures: tuple[str, ...]  # start postures of runs 1.. (cycled; () = initial)
    population_growth: float         # run r has population_size * growth**r (IPOP: 2)
    agreement_tolerance: float       # a run "reached the best" within this (relative)
    polish_fraction: float           # share of the budget for a last run from the best x
    polish_sigma: float              # its sigma0 (normalised units)
    replicas: int                    # simulations per verified candidate (median)
    verify_top: int                  # best candidates of each run that are verified
    replica_palm_m: float            # replica start jitter: palm (m) ...
    replica_angle_rad: float         # ... and finger targets (rad), standard deviations
    candidate_replicas: int          # simulations per CMA-ES candidate (median counts; 1: one)
    candidate_jitter_palm_m: float   # their start jitter: palm (m) ...
    candidate_jitter_angle_rad: float  # ... and finger targets (rad), standard deviations
    progress_interval_s: float       # progress reported at least this often in a batch
    # not a setting of the search but of the request: None = the simulator config's strength
    # (config/joints.yaml); a climber profile overrides it
    strength: float | None = None

    @classmethod
    def from_config(cls, config_dir=None, **overrides) -> "SearchSettings":
        """Every field from ``optimiser.yaml``; keyword overrides win (None values are ignored).
        A key missing from the file, or one the settings do not know, is a ValueError."""
        data = load_yaml("optimiser.yaml", config_dir)
        values: dict[str, Any] = exact_keys(section(data, "search", "optimiser.yaml"),
                                            SEARCH_KEYS, "optimiser.yaml search")
        placement = exact_keys(section(data, "placement", "optimiser.yaml"),
                               ("offset_palm_frame_m",), "optimiser.yaml placement")
        probe = exact_keys(section(data, "placement_probe", "optimiser.yaml"),
                           ("step_m", "max_steps"), "optimiser.yaml placement_probe")
        values["placement_offset_m"] = tuple(float(v) for v in placement["offset_palm_frame_m"])
        values["placement_probe_step_m"] = float(probe["step_m"])
        values["placement_probe_steps"] = int(probe["max_steps"])
        scan = exact_keys(section(data, "start_scan", "optimiser.yaml"),
                          ("palm_y_m", "palm_z_m", "postures"), "optimiser.yaml start_scan")
        values["scan_palm_y_m"] = tuple(float(v) for v in scan["palm_y_m"])
        values["scan_palm_z_m"] = tuple(float(v) for v in scan["palm_z_m"])
        values["scan_postures"] = tuple(str(v) for v in scan["postures"] or ())
        unknown = set(overrides) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown search settings: {sorted(unknown)}")
        values.update({k: v for k, v in overrides.items() if v is not None})
        values["restart_postures"] = tuple(str(v) for v in values["restart_postures"])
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
        if int(self.restarts) < 0:
            raise ValueError("restarts must be >= 0 (0: restart until the budget is spent)")
        if int(self.run_stagnation_generations) < 0:
            raise ValueError("run_stagnation_generations must be >= 0 (0: off)")
        if not (math.isfinite(self.progress_interval_s) and self.progress_interval_s > 0):
            raise ValueError("progress_interval_s must be a positive number")
        if int(self.replicas) < 1:
            raise ValueError("replicas must be >= 1")
        if int(self.candidate_replicas) < 1:
            raise ValueError("candidate_replicas must be >= 1")
        for name in ("candidate_jitter_palm_m", "candidate_jitter_angle_rad"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be a number >= 0")
        if not (math.isfinite(self.population_growth) and self.population_growth >= 1.0):
            raise ValueError("population_growth must be >= 1")
        if not (math.isfinite(self.agreement_tolerance) and 0.0 <= self.agreement_tolerance < 1.0):
            raise ValueError("agreement_tolerance must be in [0, 1)")
        for name in ("scan_palm_y_m", "scan_palm_z_m"):
            offsets = tuple(float(v) for v in getattr(self, name))
            if not offsets or not all(math.isfinite(v) and abs(v) <= self.palm_bound_m for v in offsets):
                raise ValueError(f"{name} must list at least one offset within +-palm_bound_m")
        if self.strength is not None and not (math.isfinite(self.strength) and self.strength > 0):
            raise ValueError("strength must be a positive number")
        return replace(self, max_evaluations=int(self.max_evaluations),
                       population_size=int(self.population_size), seed=int(self.seed),
                       workers=int(self.workers), restarts=int(self.restarts),
                       run_stagnation_generations=int(self.run_stagnation_generations),
                       replicas=int(self.replicas), candidate_replicas=int(self.candidate_replicas),
                       restart_postures=tuple(str(v) for v in self.restart_postures),
                       scan_palm_y_m=tuple(float(v) for v in self.scan_palm_y_m),
                       scan_palm_z_m=tuple(float(v) for v in self.scan_palm_z_m),
                       scan_postures=tuple(str(v) for v in self.scan_postures))

    @property
    def worker_count(self) -> int:
        return self.workers if self.workers > 0 else (os.cpu_count() or 1)


# the fields the ``search:`` section gives (the others come from other sections or requests)
SEARCH_KEYS = tuple(f.name for f in fields(SearchSettings)
                    if f.name not in ("placement_offset_m", "placement_probe_step_m",
                                      "placement_probe_steps", "scan_palm_y_m", "scan_palm_z_m",
                                      "scan_postures", "strength"))


@dataclass(frozen=True)
class SearchProgress:
    """Reported once per CMA-ES generation (of any restart)."""

    generation: int
    evaluations: int
    max_evaluations: int
    best_force: float          # F_max of the best evaluation so far (0.0 while none succeeded)
    best_objective: float
    sigma: float
    restart: int = 0           # index of the CMA-ES run this generation belongs to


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
    # the answer's own uncertainty: the independent CMA-ES runs, how many of them reached the
    # best F_max within agreement_tolerance (relative), and the spread (max - min) / max of those
    restarts: tuple = ()                  # RestartSummary per run
    restarts_agreeing: int = 0
    restart_spread: float = math.nan
    agreement_tolerance: float = 0.03


# ----------------------------------------------------------------------------- placement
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


@dataclass(frozen=True)
class RestartSummary:
    """One independent CMA-ES run (a "restart") of a search and the best it reached."""

    index: int
    start_posture: str         # database posture of the run's start mean ("" = database mean)
    population_size: int
    evaluations: int
    max_force: float           # F_max of the run's best evaluation (0.0 if none succeeded)
    best_objective: float
    fingertips: int
    stop_reason: str


def agreement(forces: Sequence[float], best: float, tolerance: float) -> tuple[int, float]:
    """(how many of ``forces`` lie within ``tolerance`` (relative) of ``best``, and the spread
    (max - min) / max of those that do): the uncertainty a search states about its answer."""
    if not best > 0.0:
        return 0, math.nan
    near = [f for f in forces if f > 0.0 and abs(f - best) <= tolerance * best]
    if not near:
        return 0, math.nan
    return len(near), (max(near) - min(near)) / max(near)


def jittered_start(palm, angles, rng, palm_m: float, angle_rad: float):
    """(palm, finger targets) moved by N(0, palm_m) per palm coordinate, then N(0, angle_rad) per
    finger target, drawn from ``rng`` in that order."""
    palm = np.asarray(palm, dtype=float)
    angles = np.asarray(angles, dtype=float)
    return (palm + rng.normal(0.0, palm_m, palm.size),
            angles + rng.normal(0.0, angle_rad, angles.size))


def reproduced_forces(request, count: int, settings: SearchSettings, seed: int,
                      simulator=None, config=None) -> list[float]:
    """F_max of ``count`` re-simulations of an answer's ``request`` from starts jittered by the
    search's replica jitter (``replica_palm_m``, ``replica_angle_rad``), from a generator of their
    own seeded by ``seed``: whether the simulator reproduces the answer around its start (F_max is
    chaotic in the start; an answer it does not reproduce holds only from that exact start)."""
    sim = _load_simulator(simulator)
    if config is None:
        config = simulator_config(None, sim)
    rng = np.random.default_rng([int(seed), 0xB0B])
    forces = []
    for _ in range(int(count)):
        palm, angles = jittered_start(request.palm_position_init, request.finger_angles_target, rng,
                                      settings.replica_palm_m, settings.replica_angle_rad)
        fields = dict(vars(request), palm_position_init=tuple(float(v) for v in palm),
                      finger_angles_target=[float(v) for v in angles])
        forces.append(float(sim.evaluate(sim.EvaluationRequest(**fields), config).max_force))
    return forces


class _Search:
    """One run of Algorithm 2: its restarts share the evaluation count and the best so far."""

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
        self.evaluations = self.failed = self.generations = 0
        self.canceled = False
        self.raw_best_force = 0.0     # largest F_max of any single evaluation (progress only)
        self.tick = None              # progress report while a batch runs (set per run)
        # candidates verified per run: verify_top, but at most half of a run's share of the
        # budget (a small test budget searches raw); the same for every run of the search
        share = settings.max_evaluations // max(1, settings.restarts)
        self.n_verify = (min(settings.verify_top, share // (2 * settings.replicas))
                         if settings.replicas > 1 else 0)
        # the replicas' start jitter: drawn in the calling thread, in candidate order
        self.jitter_rng = np.random.default_rng([settings.seed, 0x5EED])

    def start_of(self, posture: str) -> np.ndarray:
        """x of a start: the placement rule and a database posture ("" = the database mean)."""
        x0 = np.zeros(N_PALM + self.synergies.n_components)
        if posture:
            start = self.synergies.coefficients_of(self.synergies.posture(posture))
            x0[N_PALM:] = np.clip(start, 0.9 * self.lower[N_PALM:], 0.9 * self.upper[N_PALM:])
        return x0

    def request_of(self, x: np.ndarray, jitter=None):
        """The EvaluationRequest of x; ``jitter`` (palm m, angle rad): a replica, its start moved
        by N(0, palm) per palm coordinate and N(0, angle) per finger target."""
        palm = self.palm0 + np.asarray(x[:N_PALM]) * self.settings.palm_step_m
        angles = self.synergies.angles(np.asarray(x[N_PALM:]))
        if jitter is not None:
            palm, angles = jittered_start(palm, angles, self.jitter_rng, *jitter)
        kwargs = dict(self.base_request)
        kwargs["palm_position_init"] = tuple(float(v) for v in palm)
        kwargs["finger_angles_target"] = [float(v) for v in angles]
        return self.sim.EvaluationRequest(**kwargs)

    def count(self, request, result, value, on_evaluation):
        """Every simulation (probe, candidate or replica): counted and reported."""
        self.evaluations += 1
        if int(result.status) != STATUS_OK:
            self.failed += 1
        if on_evaluation is not None:
            on_evaluation(request, result, value)

    def record(self, x, request, result, value, on_evaluation=None, counted=False):
        """A candidate's fitness ``value`` with its representative evaluation."""
        if not counted:
            self.count(request, result, value, on_evaluation)
        if value < self.best_objective:
            self.best_objective = value
            self.best_x = np.array(x, dtype=float)
            self.best_request, self.best_result = request, result

    def unverified_may_count(self, result) -> bool:
        """Whether an evaluation that was not verified (probe, scan) may become the answer:
        always without verification; with it only a failure, which ranks below every grip (Eq.
        2's penalty) and stands where no grip is found, saying why."""
        return self.n_verify == 0 or int(result.status) != STATUS_OK

    @property
    def best_force(self) -> float:
        ok = self.best_result is not None and int(self.best_result.status) == STATUS_OK
        return float(self.best_result.max_force) if ok else 0.0

    def progress(self, sigma: float, restart: int = 0, running: int = 0) -> SearchProgress:
        """Where the search stands, with ``running`` evaluations of a batch under way. While
        verification holds the best back (no verified candidate yet), the largest raw F_max."""
        force = self.best_force if self.best_result is not None else self.raw_best_force
        return SearchProgress(self.generations, self.evaluations + running, self.settings.max_evaluations,
                              force, self.best_objective, float(sigma), restart=restart)

    def evaluate_batch(self, requests, pool, in_processes, stop):
        """[(request, result) or None (not run: stop requested)] of ``requests``, by index.

        While the batch runs, ``self.tick(done)`` reports progress every ``progress_interval_s``
        (FindMaxForce feedback stays at least that frequent when a generation is slow)."""
        def run_one(request):
            if stop():
                return None
            return request, self.sim.evaluate(request, self.config)

        if in_processes:
            submitted = []
            for request in requests:
                if stop():
                    break
                submitted.append(request)
            futures = [pool.submit(_process_evaluate, request, str(self.config.directory))
                       for request in submitted]
        else:
            futures = [pool.submit(run_one, request) for request in requests]
        pending = set(futures)
        while pending:
            _, pending = wait(pending, timeout=self.settings.progress_interval_s)
            if pending and self.tick is not None:
                self.tick(len(futures) - len(pending))
        if in_processes:
            outcomes = [(request, fut.result()) for request, fut in zip(submitted, futures)]
            return outcomes + [None] * (len(requests) - len(outcomes))
        return [fut.result() for fut in futures]      # results assigned by index

    def evaluate_candidates(self, xs, pool, in_processes, stop, on_evaluation):
        """[(fitness, request, result) or None (stopped)] of each CMA-ES candidate in ``xs``:
        ``candidate_replicas`` simulations, the first from x itself, the others from starts
        jittered by candidate_jitter_*; the fitness is their median objective and the evaluation
        the median one (the lower middle for an even count). Every simulation is counted."""
        k = self.settings.candidate_replicas
        jitter = (self.settings.candidate_jitter_palm_m, self.settings.candidate_jitter_angle_rad)
        requests = []
        for x in xs:
            requests.append(self.request_of(x))
            requests += [self.request_of(x, jitter) for _ in range(k - 1)]
        outcomes = self.evaluate_batch(requests, pool, in_processes, stop)
        groups = [outcomes[i * k:(i + 1) * k] for i in range(len(xs))]
        return [None if any(o is None for o in group) else self.median_replica([], group, on_evaluation)
                for group in groups]

    def score(self, outcomes, on_evaluation):
        """[(fitness, request, result)] of ``outcomes``, the (request, result) pairs just
        simulated: each scored by Eq. 2 and counted, in order."""
        scored = []
        for request, result in outcomes:
            value = self.objective.value(request.palm_position_init, result)
            self.count(request, result, value, on_evaluation)
            scored.append((value, request, result))
        return scored

    def median_replica(self, scored, outcomes, on_evaluation):
        """The median (fitness, request, result) of ``scored`` and of ``outcomes``, the
        (request, result) pairs just simulated (scored and counted); the lower middle for an
        even count."""
        scored = list(scored) + self.score(outcomes, on_evaluation)
        scored.sort(key=lambda t: t[0])          # stable: ties keep the replica order
        return scored[(len(scored) - 1) // 2]

    def verify(self, candidates, pool, in_processes, stop, on_evaluation, progress):
        """[(fitness, request, result)] of each (value, x, request, result) in ``candidates``:
        its own evaluation plus ``replicas`` - 1 copies with a jittered start; the fitness is
        the median objective of the k, the evaluation the median one (the lower middle for even
        k). A grip whose force holds only at one exact start (the evaluation is chaotic at the
        10 um scale) does not survive this. Runs in chunks of about a population's worth of
        simulations, calling ``progress()`` after each (one feedback per chunk, as per
        generation). Empty if a stop was requested."""
        k = self.settings.replicas
        chunk = max(1, self.settings.population_size // (k - 1))
        jitter = (self.settings.replica_palm_m, self.settings.replica_angle_rad)
        verified = []
        for c in range(0, len(candidates), chunk):
            part = candidates[c:c + chunk]
            requests = [self.request_of(x, jitter) for _, x, _, _ in part for _ in range(k - 1)]
            outcomes = self.evaluate_batch(requests, pool, in_processes, stop)
            if any(o is None for o in outcomes):
                self.canceled = True
                return []
            for i, (value, _, request, result) in enumerate(part):
                verified.append(self.median_replica([(value, request, result)],
                                                    outcomes[i * (k - 1):(i + 1) * (k - 1)],
                                                    on_evaluation))
            self.generations += 1             # a verification chunk counts as a generation
            progress()
        return verified

    def scan_start(self, rotation, posture, pool, in_processes, stop, on_evaluation) -> str:
        """The start scan, for a start that does not hold: every palm offset of
        ``scan_palm_y_m`` x ``scan_palm_z_m`` (palm frame, ``rotation`` to the world) with
        ``posture`` and each of ``scan_postures``, simulated as one batch and counted; the
        start itself (offset 0 with ``posture``) is not simulated again. The best holding one
        by Eq. 2 becomes the search's start: ``palm0`` moves to its palm and the posture to use
        is returned (``posture`` unchanged when none holds)."""
        s = self.settings
        names = [posture] + [p for p in s.scan_postures if p != posture]
        points = [(name, dy, dz) for name in names for dy in s.scan_palm_y_m for dz in s.scan_palm_z_m
                  if not (name == posture and dy == 0.0 and dz == 0.0)]
        points = points[:max(0, s.max_evaluations - self.evaluations - 1)]   # leave the search some
        starts = []
        for name, dy, dz in points:
            x = self.start_of(name)
            x[:N_PALM] = rotation @ np.array([0.0, dy, dz]) / s.palm_step_m
            starts.append(x)
        outcomes = self.evaluate_batch([self.request_of(x) for x in starts], pool, in_processes, stop)
        ran = [(name, x, outcome) for (name, _, _), x, outcome in zip(points, starts, outcomes)
               if outcome is not None]
        if len(ran) < len(points):            # a stop was requested
            self.canceled = True
        scored = [(value, name, x, request, result) for (name, x, _), (value, request, result)
                  in zip(ran, self.score([outcome for _, _, outcome in ran], on_evaluation))]
        self.generations += 1                 # the scan counts as a generation (one feedback)
        holding = [t for t in scored if int(t[4].status) == STATUS_OK]
        shift = np.zeros(N_PALM)              # none holds: the search starts as without the scan
        if holding:
            _, posture, best, _, _ = min(holding, key=lambda t: t[0])
            shift = best[:N_PALM].copy()
            self.palm0 = self.palm0 + shift * s.palm_step_m
            if self.best_x is not None:       # x of the evaluations so far: relative to the new start
                self.best_x[:N_PALM] -= shift
        for value, _, x, request, result in scored:
            if self.unverified_may_count(result):
                moved = x.copy()
                moved[:N_PALM] -= shift
                self.record(moved, request, result, value, counted=True)
        return posture

    def run_cmaes(self, index, posture, budget, pool, in_processes, stop, on_evaluation,
                  on_generation, x0=None, sigma0=None) -> RestartSummary:
        """One CMA-ES run (restart ``index``) of at most ``budget`` evaluations: ask -> evaluate
        (in parallel, assigned by index) -> tell, until pycma stops or its share of the budget
        is spent; then (``replicas`` > 1) its ``verify_top`` best candidates are verified and
        only verified candidates can become the search's answer."""
        s = self.settings
        verifying = self.n_verify > 0
        reserve = self.n_verify * (s.replicas - 1)
        k = s.candidate_replicas
        x0 = self.start_of(posture) if x0 is None else np.asarray(x0, dtype=float)
        popsize = max(2, int(round(s.population_size * s.population_growth ** index)))
        # run 0 draws from the search's seed as the single run always did; run r from (seed, r)
        rng = np.random.default_rng(s.seed if index == 0 else [s.seed, index])
        options = {
            "popsize": popsize,
            "bounds": [list(self.lower), list(self.upper)],
            "maxfevals": max(1, budget - reserve),
            "tolfun": s.tolfun,
            "tolx": s.tolx,
            "tolstagnation": s.tolstagnation_generations,
            "tolflatfitness": s.tolflatfitness,
            # our own generator instead of numpy's global one: reproducible and thread-safe
            "randn": lambda *shape: rng.standard_normal(shape),
            "verbose": -9, "verb_log": 0, "verb_disp": 0,
        }
        es = cma.CMAEvolutionStrategy(x0, s.sigma0 if sigma0 is None else sigma0, options)
        used, generation, seen = 0, 0, []
        run_best = (math.inf, None, None)          # (fitness, request, result) of this run
        stop_reason = "max_evaluations"
        # the run's best raw fitness and the generation that last improved it by more than tolfun
        best_value, better_at = math.inf, 0

        def progress(running=0):
            if on_generation is not None:
                on_generation(self.progress(es.sigma, restart=index, running=running))
        self.tick = progress

        def record_best_raw():
            """The run's best unverified candidate becomes a candidate of the answer."""
            value, _, x, request, result = min(seen, key=lambda t: (t[0], t[1]))
            self.record(x, request, result, value, counted=True)
            return value, request, result
        while True:
            if budget - reserve - used < k:
                break
            if es.stop():
                stop_reason = ",".join(sorted(es.stop()))
                break
            if s.run_stagnation_generations and generation - better_at >= s.run_stagnation_generations:
                # converged into its basin: the rest of the budget is better spent on a new run
                stop_reason = "run_stagnation"
                break
            if stop():
                self.canceled = True
                break
            if generation == 0:
                # the start (placement rule + posture) joins the first generation, so CMA-ES
                # ranks the known-good region even if the random samples around it fail
                es.inject([x0], force=True)
            xs = es.ask()
            batch = xs[:(budget - reserve - used) // k]
            values = []
            for x, group in zip(batch, self.evaluate_candidates(batch, pool, in_processes, stop,
                                                                on_evaluation)):
                if group is None:
                    self.canceled = True
                    continue
                value, request, result = group
                values.append(value)
                if int(result.status) == STATUS_OK:
                    self.raw_best_force = max(self.raw_best_force, float(result.max_force))
                if verifying:
                    seen.append((value, len(seen), np.array(x, dtype=float), request, result))
                else:
                    self.record(x, request, result, value, counted=True)
                    if value < run_best[0]:
                        run_best = (value, request, result)
            used += len(values) * k
            generation += 1
            if values and min(values) < best_value - s.tolfun:
                best_value, better_at = min(values), generation
            self.generations += 1
            if not self.canceled and len(batch) == len(xs):
                es.tell(xs, values)
            progress()
            if self.canceled:
                stop_reason = "canceled"
                break
        if verifying and not self.canceled:
            seen.sort(key=lambda t: (t[0], t[1]))
            top = [(v, x, rq, rs) for v, _, x, rq, rs in seen if int(rs.status) == STATUS_OK]
            top = top[:self.n_verify]
            verified = self.verify(top, pool, in_processes, stop, on_evaluation, progress)
            for (value, request, result), (_, x, _, _) in zip(verified, top):
                self.record(x, request, result, value, counted=True)
                if value < run_best[0]:
                    run_best = (value, request, result)
            used += len(verified) * (s.replicas - 1)
            if not top and seen:
                # no candidate of the run held, so none to verify: its best failure stands (it says
                # why the run found no grip; every failure ranks below every grip, Eq. 2's penalty)
                run_best = record_best_raw()
        if verifying and self.canceled and not self.best_force > 0.0 and seen:
            # canceled before any grip was verified: the best so far is the best raw candidate
            run_best = record_best_raw()
        best_f, _, result = run_best
        ok = result is not None and int(result.status) == STATUS_OK
        return RestartSummary(index, posture, popsize, used,
                              float(result.max_force) if ok else 0.0, best_f,
                              int(getattr(result, "fingertips_in_contact", 0)) if ok else 0,
                              stop_reason)

    def result(self, runs: Sequence[RestartSummary], wall: float) -> SearchResult:
        s = self.settings
        best = self.best_result
        success = best is not None and int(best.status) == STATUS_OK
        stop_reason = "canceled" if self.canceled else (runs[-1].stop_reason if runs else
                                                         "max_evaluations")
        force = float(best.max_force) if success else 0.0
        agreeing, spread = agreement([run.max_force for run in runs], force, s.agreement_tolerance)
        if success:
            message = (f"{'canceled: ' if self.canceled else ''}best F_max {force:.1f} N with "
                       f"{int(best.fingertips_in_contact)} fingertips after {self.evaluations} "
                       f"evaluations ({self.failed} failed); {agreeing} of {len(runs)} restarts "
                       f"within {100 * s.agreement_tolerance:.0f} % of it")
        elif best is None and self.evaluations:
            # the budget ended after the probe and the start scan, whose grips are not verified
            message = (f"{'canceled: ' if self.canceled else ''}no verified grip: the "
                       f"{self.evaluations} evaluations went to the placement probe and the start scan")
        elif best is None:
            message = "canceled before any evaluation" if self.canceled else "no evaluation ran"
        else:
            message = (f"{'canceled: ' if self.canceled else ''}no successful evaluation in "
                       f"{self.evaluations}; best failure: {best.status_name}: "
                       f"{best.status_message}")
        coeffs = tuple(float(v) for v in self.best_x[N_PALM:]) if self.best_x is not None else ()
        return SearchResult(
            success=success, message=message, max_force=force,
            best_request=self.best_request, best_result=best,
            best_objective=float(self.best_objective), evaluations=self.evaluations,
            failed_evaluations=self.failed, generations=self.generations, canceled=self.canceled,
            wall_time=wall, best_coefficients=coeffs,
            palm_position_start=tuple(float(v) for v in self.palm0), stop_reason=stop_reason,
            restarts=tuple(runs), restarts_agreeing=agreeing, restart_spread=spread,
            agreement_tolerance=s.agreement_tolerance)


def find_max_force(hand_orientation, force_direction=(0.0, 0.0, 0.0), gravity: bool = False,
                   handle=None, settings: SearchSettings | None = None,
                   on_generation: Callable[[SearchProgress], None] | None = None,
                   on_evaluation: Callable[[Any, Any, float], None] | None = None,
                   should_stop: Callable[[], bool] | None = None, config=None,
                   simulator=None, palm_position_start=None) -> SearchResult:
    """Algorithm 2: the maximum force for a hand orientation and pull direction, with its grip.

    ``on_evaluation(request, result, objective)`` is called for every evaluation in a
    deterministic order (restart, generation, then index in the population), from the calling
    thread; ``on_generation(SearchProgress)`` once when the search starts (generation 0), after
    every generation (a verification chunk counts as one) and every ``progress_interval_s`` while
    a batch runs; ``should_stop()`` is polled before each evaluation starts and between
    generations: when it returns True the search ends and returns the best so far with
    ``canceled=True``. ``simulator`` defaults to the simcore
    module (anything with ``EvaluationRequest``, ``evaluate`` and ``load_config``); ``config`` is
    its configuration (None: :func:`simulator_config` of the default folder).
    ``palm_position_start`` overrides the placement rule (and skips the placement probe).

    The search is ``settings.restarts`` independent CMA-ES runs (ask -> evaluate -> tell each),
    run one after the other: run r starts at the placement rule with the posture
    ``restart_postures[r]`` (cycled; the first run: ``initial_posture``), population
    ``population_size * population_growth**r`` and its own random stream (seed, r), and gets an
    equal share of the evaluations still left. The start x0 = (placement rule,
    ``initial_posture``) is evaluated first (the placement probe: moved out of the wall while it
    fails before its first step); if it does not hold, the start scan tries the palm offsets of
    ``scan_palm_y_m`` x ``scan_palm_z_m`` with the initial posture and ``scan_postures``, and the
    best holding one becomes the start (the placement rule of every run, and run 0's posture);
    each run's start joins its first generation. Every
    evaluation, probes included, counts against ``max_evaluations``. The answer is the best
    evaluation of all runs; ``SearchResult.restarts_agreeing`` says how many runs reached it
    within ``agreement_tolerance``.
    """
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
    postures = [settings.initial_posture or ""] + list(settings.restart_postures)
    for name in postures + list(settings.scan_postures):
        if name and name not in search.synergies.posture_names:
            raise ValueError(f"unknown start posture {name!r} (postures.yaml has "
                             f"{', '.join(search.synergies.posture_names)})")
    x0 = search.start_of(postures[0])
    if on_generation is not None:   # the first feedback: the search has started (generation 0)
        on_generation(search.progress(settings.sigma0))
    # placement probe: a start whose straight fingers or palm penetrate the handle or wall fails
    # before its first step (steps == 0) and gives CMA-ES a flat, all-failing first generation;
    # move the start out of the wall (+z) until the start itself simulates.
    start_holds = palm_position_start is not None      # a caller's start is taken as it is
    if palm_position_start is None:
        for _ in range(min(settings.placement_probe_steps, settings.max_evaluations)):
            request = search.request_of(x0)
            result = sim.evaluate(request, config)
            value = search.score([(request, result)], on_evaluation)[0][0]
            if search.unverified_may_count(result):
                search.record(x0, request, result, value, counted=True)
            start_holds = int(result.status) == STATUS_OK
            if start_holds or int(getattr(result, "steps", 1)) > 0:
                break
            search.palm0 = search.palm0 + np.array([0.0, 0.0, settings.placement_probe_step_m])
    stop = should_stop or (lambda: False)
    pool, in_processes = _make_pool(settings, sim, config)
    runs: list[RestartSummary] = []
    polish = int(round(settings.polish_fraction * settings.max_evaluations))
    with pool:
        if not start_holds and not stop():
            # the start does not hold (steep pulls: the grips lie further back from the edge):
            # CMA-ES around a failing start spends its budget on failures; start where one holds
            postures[0] = search.scan_start(quaternion_matrix(hand_orientation), postures[0], pool,
                                            in_processes, stop, on_evaluation)
            if on_generation is not None:
                on_generation(search.progress(settings.sigma0))
        r = 0
        while settings.restarts == 0 or r < settings.restarts:
            left = settings.max_evaluations - polish - search.evaluations
            if left <= 0 or search.canceled:
                break
            # a fixed number of runs shares what is left equally; open-ended restarts (0) give
            # each run all of it (it ends on stagnation) until less than a generation is left
            budget = left // (settings.restarts - r) if settings.restarts else left
            if settings.restarts == 0 and budget < settings.population_size:
                break
            if budget < 2:
                r += 1
                continue
            posture = postures[0] if r == 0 else postures[1 + (r - 1) % (len(postures) - 1)] \
                if len(postures) > 1 else postures[0]
            runs.append(search.run_cmaes(r, posture, budget, pool, in_processes, stop,
                                         on_evaluation, on_generation))
            r += 1
            if settings.restarts == 0 and runs[-1].evaluations == 0:   # pycma stopped at once
                break
        left = settings.max_evaluations - search.evaluations
        if polish and left >= 2 and search.best_x is not None and not search.canceled:
            runs.append(search.run_cmaes(len(runs), "best", left, pool, in_processes, stop,
                                         on_evaluation, on_generation, x0=search.best_x,
                                         sigma0=settings.polish_sigma))
    return search.result(runs, time.monotonic() - t_start)
