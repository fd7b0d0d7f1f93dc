"""Algorithm 2's settings, as ``config/optimiser.yaml`` ``search:`` groups them.

Every type mirrors one group of the file and has no value of its own:
``SearchSettings.from_config`` reads them all (:func:`hand_grip_node.core.config.build_settings`),
and each field is checked by the rule it is declared with, so a wrong value is a ``SettingsError``
with the field's full name (``search.cmaes.sigma0``). What each value means and where it came
from: the one comment line beside it in the file.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import ClassVar

from ..core.config import (BOOL, INTEGER, NAME_OR_NONE, NAMES, NON_NEGATIVE, POSITIVE, Settings,
                           SettingsError, count_rule, finite, list_rule, one_of, rule)

_OFFSETS = list_rule(float, "a list of at least one offset (m)", nonempty=True, item=math.isfinite)


@dataclass(frozen=True)
class Cmaes(Settings):
    """pycma's options of one run (normalised units; tolerances in pycma's names)."""

    sigma0: float = rule(POSITIVE)
    tolfun: float = rule(NON_NEGATIVE)             # objective units
    tolx: float = rule(NON_NEGATIVE)
    tolstagnation_generations: int = rule(count_rule(1))
    tolflatfitness: int = rule(count_rule(1))      # generations of equal fitness


@dataclass(frozen=True)
class SearchSpace(Settings):
    """x = (palm offset / palm_step_m, synergy coefficients), bounded: +-palm_bound_m around the
    placement rule, +-coefficient_bound standard deviations."""

    palm_step_m: float = rule(POSITIVE)
    palm_bound_m: float = rule(POSITIVE)
    coefficient_bound: float = rule(POSITIVE)


@dataclass(frozen=True)
class Restarts(Settings):
    """Independent CMA-ES runs, one after the other, sharing the budget."""

    # 0: each run is given all that is left, until less than a generation is
    count: int = rule(count_rule(0, " (0: restart until the budget is spent)"))
    postures: tuple = rule(NAMES)          # start postures of runs 1.. (cycled; () = the initial)
    population_growth: float = rule((float, finite(1.0), "a number >= 1"))   # run r: size * growth**r
    agreement_tolerance: float = rule((float, lambda v: 0.0 <= v < 1.0, "in [0, 1)"))   # relative


@dataclass(frozen=True)
class Replicas(Settings):
    """Simulations of one candidate from jittered starts (N(0, jitter_palm_m) per palm coordinate,
    N(0, jitter_angle_rad) per finger target); it counts with their median."""

    replicas: int = rule(count_rule(1))
    jitter_palm_m: float = rule(NON_NEGATIVE)
    jitter_angle_rad: float = rule(NON_NEGATIVE)

    @property
    def jitter(self) -> tuple[float, float]:
        return self.jitter_palm_m, self.jitter_angle_rad


@dataclass(frozen=True)
class Verification(Replicas):
    """The ``top`` best candidates of each run, re-simulated: only verified ones can win."""

    top: int = rule(count_rule(0))


@dataclass(frozen=True)
class NoiseHandling(Replicas):
    """pycma's noise handling (UH-CMA-ES, ``cma.NoiseHandler``): every simulation of a candidate
    starts jittered (``jitter_*``), so Eq. 2 is noisy; each generation ``reevaluations``
    candidates are simulated again, and where their ranks change the handler widens the step and
    gives each candidate more simulations (``replicas`` at most; their median counts)."""

    enabled: bool = rule(BOOL)
    reevaluations: int = rule(count_rule(1))


@dataclass(frozen=True)
class PlacementProbe(Settings):
    """A start that penetrates the handle or wall steps ``step_m`` out of the wall (+z), at most
    ``max_steps`` times."""

    step_m: float = rule(POSITIVE)
    max_steps: int = rule(count_rule(0))


@dataclass(frozen=True)
class StartScan(Settings):
    """A start that does not hold: these palm offsets (palm frame y x z) x postures are tried."""

    palm_y_m: tuple = rule(_OFFSETS)
    palm_z_m: tuple = rule(_OFFSETS)
    postures: tuple = rule(NAMES)          # besides the initial posture


@dataclass(frozen=True)
class SearchSettings(Settings):
    """Algorithm 2's settings: ``search:`` of ``config/optimiser.yaml``, group by group."""

    FILE: ClassVar[str] = "optimiser.yaml"
    SECTION: ClassVar[str] = "search"

    max_evaluations: int = rule(count_rule(1))
    population_size: int = rule(count_rule(2))
    seed: int = rule(INTEGER)
    workers: int = rule(count_rule(0, " (0: one per core)"))
    parallel: str = rule(one_of("threads", "processes"))   # threads: simcore releases the GIL
    stage2: str = rule(one_of("fast", "ramp"))
    initial_posture: str | None = rule(NAME_OR_NONE)    # run 0's start (None: the database mean)
    progress_interval_s: float = rule(POSITIVE)   # progress reported at least this often in a batch
    cmaes: Cmaes = rule()
    space: SearchSpace = rule()
    restarts: Restarts = rule()
    verification: Verification = rule()
    candidates: Replicas = rule()
    noise_handling: NoiseHandling = rule()
    placement_probe: PlacementProbe = rule()
    start_scan: StartScan = rule()

    def __post_init__(self):
        super().__post_init__()
        bound = self.space.palm_bound_m
        for name in ("palm_y_m", "palm_z_m"):    # the scan's starts must lie inside the space
            if not all(abs(v) <= bound for v in getattr(self.start_scan, name)):
                raise SettingsError(f"start_scan.{name}", "must list offsets within "
                                    f"+-space.palm_bound_m ({bound} m)")
        if self.noise_handling.enabled and (self.candidates.replicas > 1 or self.verification.replicas > 1):
            # the handler decides the simulations per candidate itself, and verifies nothing
            raise SettingsError("noise_handling.enabled", "needs candidates.replicas and "
                                "verification.replicas 1 (it sets the simulations per candidate)")

    @property
    def worker_count(self) -> int:
        return self.workers if self.workers > 0 else (os.cpu_count() or 1)
