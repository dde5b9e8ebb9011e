"""A tuner for the smooth law: shortest settle time under a residual-energy bound.

Problem
-------
Over the smooth law's settings ``(T1, alpha, beta, phi)`` (eqs 11-22) minimise the
settle time of a slew subject to

* residual elastic energy (at the settle time) <= ``bound`` J, by default
  :data:`DEFAULT_BOUND_FACTOR` times that of closed-loop bang-bang on the same slew and
  plant (the project's goal);
* the sampled law stable at the origin: ``SmoothSlew.max_stable_step() >= control_dt``
  (a setting that chatters between +-u0 once it arrives is refused before it is run).

It is searched on the modal plant (exact ZOH, about 1 s per run) and the winner is then
confirmed on MuJoCo against MuJoCo's own bang-bang.

The unit of the tanh arguments is a reparametrisation, not a separate choice. With
``k = 180/pi``, ``tanh_unit="deg"`` with widths ``(1 - alpha, 1 - beta)`` and deadband
``phi`` gives the same torque at every state as ``"rad"`` with ``((1 - alpha)/k,
(1 - beta)/k)`` and ``phi/k`` (every argument is ``k`` times the rad one:
:func:`equivalent_settings`, tested). The search therefore runs in rad over widths
``1 - alpha``, ``1 - beta`` from :data:`WIDTH_RANGE` on a log scale, whose sharp end
holds the deg readings of the paper's Fig 3 and 4 settings; the winner is also given
in deg when it has a deg form (both widths at most 1/k).

Search
------
1. A scrambled Sobol sample (seeded) of the unit cube mapped to the box of
   :class:`SearchSpace`: ``T1`` linear, the widths log-uniform, ``phi`` linear as a
   fraction of the rigid peak rate ``sqrt(u0 |e0| / I)``.
2. Nelder-Mead (the method of ``scipy.optimize.minimize``, bounded) from the best few
   points, on the penalised objective ``t_settle + ENERGY_PENALTY_S * max(0, log10(E /
   bound))`` (never settled: the run length and the final energy); the searches run side
   by side, every step's trial points of every search in one batch (:func:`refine`).
3. The best feasible candidate (every candidate's settings are already rounded to 4
   significant digits, so the winner is exactly what was run and what is saved) is run
   on the confirmation plant, against that plant's own bang-bang.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.stats.qmc

from spaceslew.control.smooth import TANH_UNITS, SmoothSlew
from spaceslew.errors import ParameterError, require_int, require_positive
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import default_duration
from spaceslew.studies.batched import BATCH_PLANTS, batch_metrics
from spaceslew.studies.defaults import (
    TUNE_BOUND_FACTOR,
    TUNE_MAX_EVALS,
    TUNE_SAMPLES,
    TUNE_STARTS,
)
from spaceslew.studies.parallel import run_parallel, simulate_metrics

#: Default energy bound as a fraction of bang-bang's residual elastic energy, and the
#: search's defaults (Sobol points, Nelder-Mead starts, evaluations per start): in
#: :mod:`spaceslew.studies.defaults`, which the CLI's --help reads without SciPy.
DEFAULT_BOUND_FACTOR = TUNE_BOUND_FACTOR
DEFAULT_SAMPLES = TUNE_SAMPLES
DEFAULT_STARTS = TUNE_STARTS
DEFAULT_MAX_EVALS = TUNE_MAX_EVALS
#: Search box: T1 in s; widths 1 - alpha and 1 - beta (dimensionless, rad reading);
#: phi as a fraction of the rigid peak rate sqrt(u0 |e0| / I).
T1_RANGE_S = (0.0, 1.5)
WIDTH_RANGE = (1e-3, 1.0)
PHI_RANGE = (0.0, 0.5)
#: s of settle time charged per decade of residual energy above the bound: more than
#: any settle-time difference within a run, so the bound dominates.
ENERGY_PENALTY_S = 10.0
#: Nelder-Mead's initial simplex edge in unit-cube coordinates, and its tolerances.
SIMPLEX_EDGE = 0.08
SIMPLEX_XATOL = 2e-3
SIGNIFICANT_DIGITS = 4


def _significant(value: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    return float(f"{value:.{digits}g}")


@dataclass(frozen=True)
class SearchSpace:
    """The box searched, and the map from the unit cube ``u in [0, 1]^4`` to settings.

    Attributes:
        peak_rate: rad/s, the rigid peak rate ``sqrt(u0 |e0| / I)`` of the slew (phi's
            scale).
        T1_range: s. width_range: of ``1 - alpha`` and ``1 - beta``.
        phi_range: fractions of ``peak_rate``.
    """

    peak_rate: float
    T1_range: tuple[float, float] = T1_RANGE_S
    width_range: tuple[float, float] = WIDTH_RANGE
    phi_range: tuple[float, float] = PHI_RANGE

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> SearchSpace:
        design = scenario.design_params
        angle = abs(scenario.initial_error)
        return cls(math.sqrt(design.max_torque * angle / design.total_inertia))

    def settings(self, u: Sequence[float]) -> dict[str, Any]:
        """Smooth-law settings (rad) of a unit-cube point, 4 significant digits."""
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        (t_lo, t_hi), (w_lo, w_hi), (p_lo, p_hi) = (
            self.T1_range,
            self.width_range,
            self.phi_range,
        )
        widths = [_significant(w_lo * (w_hi / w_lo) ** x) for x in u[1:3]]
        return {
            "T1": _significant(t_lo + (t_hi - t_lo) * u[0]),
            "alpha": float(f"{1.0 - widths[0]:.10g}"),
            "beta": float(f"{1.0 - widths[1]:.10g}"),
            "phi": _significant(self.peak_rate * (p_lo + (p_hi - p_lo) * u[3])),
            "tanh_unit": "rad",
        }


def equivalent_settings(settings: Mapping[str, Any], unit: str) -> dict[str, Any] | None:
    """The same law written with ``tanh_unit = unit`` (module docstring), or None if it
    has no such form (a width above 1 once converted)."""
    if unit not in TANH_UNITS:
        raise ParameterError(f"tanh_unit must be one of {sorted(TANH_UNITS)}, got {unit!r}")
    scale = TANH_UNITS[unit] / TANH_UNITS[settings.get("tanh_unit", "rad")]
    widths = [(1.0 - settings[key]) * scale for key in ("alpha", "beta")]
    if any(w > 1.0 for w in widths):
        return None
    return {
        **settings,
        "alpha": 1.0 - widths[0],
        "beta": 1.0 - widths[1],
        "phi": settings.get("phi", 0.0) * scale,
        "tanh_unit": unit,
    }


def max_stable_step(scenario: Scenario, settings: Mapping[str, Any]) -> float:
    """s, :meth:`SmoothSlew.max_stable_step` of ``settings`` planned on the scenario."""
    design = scenario.design_params
    law = SmoothSlew(design.total_inertia, design.max_torque, **settings)
    law.plan(0.0, scenario.start(), scenario.target())
    return law.max_stable_step()


@dataclass(frozen=True)
class Candidate:
    """One evaluated setting (metrics on the search plant; None if refused unstable)."""

    settings: dict[str, Any]
    max_stable_step: float  # s
    metrics: Mapping[str, float | int | None] | None
    stage: str  # "sample", "refine" or "winner"

    @property
    def stable(self) -> bool:
        return self.metrics is not None

    @property
    def settle_time(self) -> float | None:
        return None if self.metrics is None else self.metrics["settle_time"]  # type: ignore[return-value]

    @property
    def residual_energy(self) -> float | None:
        return None if self.metrics is None else self.metrics["residual_elastic_energy"]  # type: ignore[return-value]

    def feasible(self, bound: float) -> bool:
        energy = self.residual_energy
        return self.settle_time is not None and energy is not None and energy <= bound

    def objective(self, bound: float, duration: float) -> float:
        """s, the penalised objective of the module docstring (inf if unstable)."""
        if self.metrics is None:
            return math.inf
        settled = self.settle_time is not None
        time = float(self.settle_time) if settled else duration
        energy = self.residual_energy if settled else self.metrics["final_elastic_energy"]
        excess = max(0.0, math.log10(max(float(energy), 1e-300) / bound))  # type: ignore[arg-type]
        return time + ENERGY_PENALTY_S * excess

    def as_dict(self) -> dict[str, Any]:
        return {
            "settings": self.settings,
            "max_stable_step": self.max_stable_step,
            "metrics": None if self.metrics is None else dict(self.metrics),
            "stage": self.stage,
        }


def _scenario(base: Scenario, settings: Mapping[str, Any]) -> Scenario:
    return base.with_(law="smooth", settings=dict(settings))


def evaluate(base: Scenario, settings: Mapping[str, Any], stage: str) -> Candidate:
    """Run ``settings`` on ``base`` in this process (refused unstable: not run)."""
    step = max_stable_step(base, settings)
    if step < base.control_dt:
        return Candidate(dict(settings), step, None, stage)
    return Candidate(dict(settings), step, simulate_metrics(_scenario(base, settings)), stage)


def evaluate_many(
    base: Scenario,
    settings: Sequence[Mapping[str, Any]],
    stage: str,
    workers: int | None,
    progress: bool,
) -> list[Candidate]:
    """Evaluate as batches (:func:`spaceslew.studies.batched.batch_metrics`; a plant
    without a batch form in parallel); unstable settings are refused without a run."""
    steps = [max_stable_step(base, s) for s in settings]
    runnable = [i for i, step in enumerate(steps) if step >= base.control_dt]
    scenarios = [_scenario(base, settings[i]) for i in runnable]
    if base.plant in BATCH_PLANTS:
        metrics = batch_metrics(scenarios)
    else:
        metrics = run_parallel(scenarios, simulate_metrics, workers, f"tune: {stage}", progress)
    by_index = dict(zip(runnable, metrics, strict=True))
    return [
        Candidate(dict(s), step, by_index.get(i), stage)
        for i, (s, step) in enumerate(zip(settings, steps, strict=True))
    ]


def _initial_simplex(start: np.ndarray) -> np.ndarray:
    """The start and a step of :data:`SIMPLEX_EDGE` along each axis (clipped to the cube)."""
    return np.array(
        [start] + [np.clip(start + SIMPLEX_EDGE * e, 0.0, 1.0) for e in np.eye(start.size)]
    )


def refine(
    base: Scenario, space: SearchSpace, starts: Sequence[Sequence[float]], bound: float,
    max_evals: int, workers: int | None = None, progress: bool = True,
) -> list[Candidate]:  # fmt: skip
    """Nelder-Mead from each of ``starts`` (unit-cube points), side by side: every step's
    trial points of every search are evaluated as one batch (:func:`evaluate_many`,
    :func:`spaceslew.studies.nelder_mead.nelder_mead`); each search visits the points of
    SciPy's bounded Nelder-Mead on the penalised objective. Returns, per search in order,
    the candidates it visited (each setting once; settings met again are not re-run)."""
    from spaceslew.io.progress import progress_bar
    from spaceslew.studies.nelder_mead import nelder_mead

    duration = base.duration or default_duration(base)
    known: dict[tuple, Candidate] = {}

    def key(u: np.ndarray) -> tuple:
        return tuple(sorted(space.settings(u).items()))

    def objectives(points: list[np.ndarray]) -> list[float]:
        keys = [key(u) for u in points]
        new = list(dict.fromkeys(k for k in keys if k not in known))
        for k, found in zip(new, evaluate_many(base, [dict(k) for k in new], "refine",
                                               workers, False), strict=True):  # fmt: skip
            known[k] = found
        bar.update(len(new))
        return [known[k].objective(bound, duration) for k in keys]

    simplices = [_initial_simplex(np.asarray(u, dtype=float)) for u in starts]
    with progress_bar(None, "tune: refine", progress) as bar:
        visits = nelder_mead(simplices, objectives, (0.0, 1.0), max_evals, SIMPLEX_XATOL, 1e-3)
    candidates = []
    for visited in visits:
        mine = {key(u): None for u, _ in visited}
        candidates += [known[k] for k in mine]
    return candidates


@dataclass
class TuneResult:
    """What the tuner found.

    Attributes:
        settings: the winner's smooth-law settings (rad; write them with
            :func:`spaceslew.io.settings_file.settings_toml`).
        bound: J, the residual-energy bound on the search plant.
        reference: bang-bang's metrics on the search plant.
        winner: the winning candidate (its metrics on the search plant).
        candidates: every evaluated candidate, in order.
        confirmation: on the confirmation plant, ``{"plant", "bang_bang", "winner",
            "bound", "feasible"}``, or None if not confirmed.
    """

    settings: dict[str, Any]
    bound: float
    reference: Mapping[str, Any]
    winner: Candidate
    candidates: list[Candidate] = field(default_factory=list)
    confirmation: dict[str, Any] | None = None

    @property
    def settle_time_ratio(self) -> float | None:
        t = self.winner.settle_time
        return None if t is None else t / float(self.reference["t_rigid"])

    def as_dict(self) -> dict[str, Any]:
        return {
            "settings": self.settings,
            "deg_equivalent": equivalent_settings(self.settings, "deg"),
            "bound": self.bound,
            "bang_bang": dict(self.reference),
            "winner": self.winner.as_dict(),
            "settle_time_ratio": self.settle_time_ratio,
            "confirmation": self.confirmation,
            "evaluations": len(self.candidates),
        }


def _best(candidates: Sequence[Candidate], bound: float, duration: float) -> Candidate:
    feasible = [c for c in candidates if c.feasible(bound)]
    if feasible:
        return min(feasible, key=lambda c: float(c.settle_time))  # type: ignore[arg-type]
    return min(candidates, key=lambda c: c.objective(bound, duration))


def tune(
    base: Scenario,
    bound_factor: float = DEFAULT_BOUND_FACTOR,
    samples: int = DEFAULT_SAMPLES,
    starts: int = DEFAULT_STARTS,
    max_evals: int = DEFAULT_MAX_EVALS,
    seed: int = 0,
    workers: int | None = None,
    confirm_plant: str | None = "mujoco",
    progress: bool = True,
) -> TuneResult:
    """Tune the smooth law for ``base``'s slew on ``base.plant`` (module docstring).

    Raises:
        ParameterError: bad counts or bound factor.
    """
    require_positive("bound_factor", bound_factor)
    require_int("samples", samples, minimum=1)
    require_int("starts", starts, minimum=0)
    require_int("max_evals", max_evals, minimum=1)
    reference = simulate_metrics(base.with_(law="bang-bang", settings={}))
    reference_energy = reference["residual_elastic_energy"] or reference["final_elastic_energy"]
    bound = bound_factor * float(reference_energy)  # type: ignore[arg-type]
    duration = base.duration or default_duration(base)
    space = SearchSpace.for_scenario(base)
    points = _sobol(samples, seed)
    candidates = evaluate_many(
        base, [space.settings(u) for u in points], "sample", workers, progress
    )
    order = np.argsort([c.objective(bound, duration) for c in candidates])
    chosen = [tuple(points[i]) for i in order[:starts] if candidates[i].stable]
    candidates += refine(base, space, chosen, bound, max_evals, workers, progress)
    best = _best(candidates, bound, duration)
    winner = replace(best, stage="winner")
    result = TuneResult(dict(best.settings), bound, reference, winner, candidates)
    if confirm_plant is not None:
        result.confirmation = confirm(
            base.with_(plant=confirm_plant), best.settings, bound_factor, workers, progress
        )
    return result


def _sobol(samples: int, seed: int) -> np.ndarray:
    """``samples`` scrambled Sobol points of the unit 4-cube (a power of 2 balances best;
    scipy's warning about other counts is silenced: they are still a fair sample)."""
    sobol = scipy.stats.qmc.Sobol(4, scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*balance properties.*")
        return sobol.random(samples)


def confirm(
    base: Scenario,
    settings: Mapping[str, Any],
    bound_factor: float = DEFAULT_BOUND_FACTOR,
    workers: int | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """The settings and bang-bang on ``base`` (e.g. MuJoCo): metrics and the verdict."""
    runs = [base.with_(law="bang-bang", settings={}), _scenario(base, settings)]
    label = f"tune: confirm ({base.plant})"
    bang, winner = run_parallel(runs, simulate_metrics, workers, label, progress)
    reference = bang["residual_elastic_energy"] or bang["final_elastic_energy"]
    bound = bound_factor * float(reference)  # type: ignore[arg-type]
    energy = winner["residual_elastic_energy"]
    return {
        "plant": base.plant,
        "bang_bang": dict(bang),
        "winner": dict(winner),
        "bound": bound,
        "feasible": winner["settle_time"] is not None and energy is not None and energy <= bound,
    }
