"""Robustness: laws designed on the nominal spacecraft, flown on dispersed ones.

Every controller is designed on the nominal spacecraft (``Scenario.design``) and run on
plants whose flexural rigidity, hub inertia and linear density are dispersed by up to
:data:`DISPERSION` (relative half-widths: EI +-20 %, hub inertia +-10 %, linear density
+-10 %), either

* seeded Monte Carlo (:func:`monte_carlo_plants`): each factor uniform in
  ``[1 - d, 1 + d]``, independent, from ``numpy.random.default_rng(seed)``; or
* a grid (:func:`grid_plants`): every combination of ``{1 - d, 1, 1 + d}``
  (27 plants, the corners of the box included).

For each law the distribution over the plants of the settle time (and its ratio to the
plant's own rigid-body minimum time, eq 10) and of the residual elastic energy is
summarised by its median, 90th percentile and maximum, with the final |error| (what a run
that never settles is left with). A run that never settles counts
as infinitely slow and energetic; the statistics are order statistics (no
interpolation), so they stay defined (``inf``) when such runs are among them.

On the modal and MuJoCo plants the runs go as batches, one per law
(:func:`spaceslew.studies.batched.batch_metrics`, the campaign's machinery); on the
rotating modal plant in parallel over the machine's cores
(:func:`spaceslew.studies.parallel.run_parallel`).

Measured (15 deg, modal plant, ``spaceslew robustness --grid``, 27 plants, 1.7 min on 2
cores): the tuned smooth law settles on every plant, median 5.01 s (1.99 t_rigid), p90
5.65 s, max 5.73 s, residual energy median 1.3e-5 J, max 2.6e-5 J; the open-loop ZVD
shaped bang-bang settles on 2 of 27 (a total-inertia error leaves the hub short of the
target, median 0.53 deg, max 1.7 deg); the terminal LQR with the privileged modal state
on 5 of 27 (its re-planning near t_f saturates the torque when the first-mode frequency
is off, and the regulator after t_f does not remove what is left).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from spaceslew.errors import ParameterError, require_int
from spaceslew.io.table import format_table
from spaceslew.params import SpacecraftParams
from spaceslew.sim.results import format_metric
from spaceslew.sim.scenario import Scenario
from spaceslew.studies.batched import BATCH_PLANTS, batch_metrics
from spaceslew.studies.compare import Entry, default_entries
from spaceslew.studies.defaults import ROBUSTNESS_LAWS, ROBUSTNESS_SAMPLES
from spaceslew.studies.parallel import run_parallel, simulate_metrics

#: Relative half-widths of the dispersion (EI +-20 %, inertia and density +-10 %).
DISPERSION: Mapping[str, float] = {
    "flexural_rigidity": 0.20,
    "hub_inertia": 0.10,
    "linear_density": 0.10,
}
#: Laws studied by default (labels of :func:`spaceslew.studies.compare.default_entries`)
#: and the Monte Carlo sample count (:mod:`spaceslew.studies.defaults`).
DEFAULT_LAWS = ROBUSTNESS_LAWS
DEFAULT_SAMPLES = ROBUSTNESS_SAMPLES
#: Quantiles reported, as (name, q).
QUANTILES = (("median", 0.5), ("p90", 0.9), ("max", 1.0))


def dispersed(nominal: SpacecraftParams, factors: Mapping[str, float]) -> SpacecraftParams:
    """``nominal`` with each named field multiplied by its factor."""
    unknown = sorted(set(factors) - set(nominal.to_dict()))
    if unknown:
        raise ParameterError(f"unknown spacecraft field(s) {unknown}")
    return replace(nominal, **{k: getattr(nominal, k) * f for k, f in factors.items()})


def monte_carlo_plants(
    nominal: SpacecraftParams,
    samples: int,
    seed: int,
    dispersion: Mapping[str, float] = DISPERSION,
) -> list[SpacecraftParams]:
    """``samples`` plants with independent uniform factors in ``[1 - d, 1 + d]``."""
    require_int("samples", samples, minimum=1)
    rng = np.random.default_rng(seed)
    names = list(dispersion)
    half = np.array([dispersion[n] for n in names])
    factors = 1.0 + rng.uniform(-1.0, 1.0, size=(samples, len(names))) * half
    return [dispersed(nominal, dict(zip(names, row, strict=True))) for row in factors]


def grid_plants(
    nominal: SpacecraftParams, dispersion: Mapping[str, float] = DISPERSION
) -> list[SpacecraftParams]:
    """Every combination of the factors ``{1 - d, 1, 1 + d}`` (3^n plants)."""
    levels = [(1.0 - d, 1.0, 1.0 + d) for d in dispersion.values()]
    return [
        dispersed(nominal, dict(zip(dispersion, combo, strict=True)))
        for combo in itertools.product(*levels)
    ]


def robustness_entries(
    labels: Sequence[str] = DEFAULT_LAWS, tuned: Mapping[str, Any] | None = None
) -> list[Entry]:
    """The compare entries with these labels, in that order."""
    known = {e.label: e for e in default_entries(tuned)}
    unknown = [label for label in labels if label not in known]
    if unknown:
        raise ParameterError(f"unknown law(s) {unknown}; available: {sorted(known)}")
    repeated = sorted({label for label in labels if list(labels).count(label) > 1})
    if repeated:
        raise ParameterError(f"law(s) {repeated} given more than once")
    return [known[label] for label in labels]


@dataclass(frozen=True)
class Sample:
    """One law on one dispersed plant."""

    law: str
    plant: SpacecraftParams
    metrics: Mapping[str, float | int | None]

    @property
    def settle_time(self) -> float:
        """s (inf if it never settled)."""
        t = self.metrics["settle_time"]
        return math.inf if t is None else float(t)

    @property
    def settle_time_ratio(self) -> float:
        return self.settle_time / float(self.metrics["t_rigid"])  # type: ignore[arg-type]

    @property
    def residual_energy(self) -> float:
        """J (inf if it never settled)."""
        e = self.metrics["residual_elastic_energy"]
        return math.inf if e is None else float(e)

    @property
    def final_error_deg(self) -> float:
        """deg, |e| at the end of the run (what an unsettled run is left with)."""
        return abs(float(self.metrics["final_error_deg"]))  # type: ignore[arg-type]

    def as_dict(self) -> dict[str, Any]:
        factors = {k: v for k, v in self.plant.to_dict().items() if k in DISPERSION}
        return {"law": self.law, "plant": factors, "metrics": dict(self.metrics)}


def order_statistic(values: Sequence[float], q: float) -> float:
    """The smallest value with at least a fraction ``q`` of the values at or below it."""
    ordered = sorted(values)
    index = max(0, math.ceil(q * len(ordered)) - 1)
    return ordered[index]


def distribution(samples: Sequence[Sample]) -> dict[str, Any]:
    """Median, p90 and max of settle time, its ratio, residual energy and final |error|;
    the never-settled count."""
    columns = {
        "settle_time": [s.settle_time for s in samples],
        "settle_time_ratio": [s.settle_time_ratio for s in samples],
        "residual_elastic_energy": [s.residual_energy for s in samples],
        "final_error_deg": [s.final_error_deg for s in samples],
    }
    summary: dict[str, Any] = {"runs": len(samples)}
    summary["never_settled"] = sum(math.isinf(s.settle_time) for s in samples)
    for name, values in columns.items():
        summary[name] = {label: order_statistic(values, q) for label, q in QUANTILES}
    return summary


@dataclass
class RobustnessStudy:
    """The samples of every law and their distributions."""

    samples: list[Sample]
    laws: list[str]
    nominal: SpacecraftParams

    def of(self, law: str) -> list[Sample]:
        return [s for s in self.samples if s.law == law]

    def summary(self) -> dict[str, dict[str, Any]]:
        return {law: distribution(self.of(law)) for law in self.laws}

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (inf written as None)."""
        return _finite_or_none(
            {
                "dispersion": dict(DISPERSION),
                "nominal": self.nominal.to_dict(),
                "summary": self.summary(),
                "samples": [s.as_dict() for s in self.samples],
            }
        )


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    return value


def check_cost(
    base: Scenario, entries: Sequence[Entry], n_plants: int, workers: int | None
) -> float:
    """The study's estimated wall time (s), from one run per entry, refused above the
    limit unless ``base.force`` (:func:`spaceslew.sim.study_cost.check_study_cost`):
    callable before the plants are drawn."""
    from spaceslew.sim.study_cost import check_study_cost
    from spaceslew.studies.parallel import default_workers

    sample = [
        base.with_(design=base.design_params, law=e.law, settings=dict(e.settings))
        for e in entries
    ]
    batched = base.plant in BATCH_PLANTS
    processes = 1 if batched else workers or default_workers(n_plants * len(entries))
    weights = [n_plants] * len(entries)
    return check_study_cost(sample, processes, "robustness", weights=weights, batched=batched)


def study(
    base: Scenario,
    plants: Sequence[SpacecraftParams],
    entries: Sequence[Entry],
    workers: int | None = None,
    progress: bool = True,
) -> RobustnessStudy:
    """Run every entry, designed on ``base.design_params``, on every plant (its
    estimated wall time checked first: :func:`check_cost`)."""
    nominal = base.design_params
    check_cost(base, entries, len(plants), workers)
    jobs = [
        (
            entry,
            plant,
            base.with_(
                spacecraft=plant, design=nominal, law=entry.law, settings=dict(entry.settings)
            ),
        )
        for entry in entries
        for plant in plants
    ]
    scenarios = [scenario for _, _, scenario in jobs]
    if base.plant in BATCH_PLANTS:
        metrics = batch_metrics(scenarios)
    else:
        metrics = run_parallel(scenarios, simulate_metrics, workers, "robustness", progress)
    samples = [
        Sample(entry.label, plant, m) for (entry, plant, _), m in zip(jobs, metrics, strict=True)
    ]
    return RobustnessStudy(samples, [e.label for e in entries], nominal)


_TABLE_ROWS = (
    ("settle_time", "settle (s)", "{:.3f}"),
    ("settle_time_ratio", "settle / t_rigid", "{:.2f}"),
    ("residual_elastic_energy", "residual E (J)", "{:.2e}"),
    ("final_error_deg", "final |e| (deg)", "{:.2e}"),
)


def format_summary(result: RobustnessStudy) -> str:
    """A text table: per law and metric, median / p90 / max, and the never-settled count."""
    summary = result.summary()
    head = ["law", "metric", *(name for name, _ in QUANTILES)]
    body = []
    for law, dist in summary.items():
        for key, title, fmt in _TABLE_ROWS:
            cells = [format_metric(dist[key][name], fmt) for name, _ in QUANTILES]
            body.append([law, title, *cells])
        body.append([law, "never settled", f"{dist['never_settled']}/{dist['runs']}", "", ""])
    return format_table(head, body, left=2)
