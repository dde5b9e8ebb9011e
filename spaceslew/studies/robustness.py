"""Robustness: laws designed on the nominal spacecraft, flown on dispersed ones.

Every controller is designed on the nominal spacecraft (``Scenario.design``) and run on
plants whose flexural rigidity, hub inertia and linear density are dispersed by up to
:data:`DISPERSION` (relative half-widths: EI +-20 %, hub inertia +-10 %, linear density
+-10 %), either

* seeded Monte Carlo, a campaign preset (:func:`monte_carlo_study`): the laws and the
  dispersions (each uniform in ``nominal (1 +- d)``) become a campaign spec
  (:func:`campaign_document`, :mod:`spaceslew.studies.campaign_spec`), run ``i`` draws
  its plant from the spec's ``SeedSequence(seed)`` child ``i``, and the campaign engine
  runs it (:func:`spaceslew.studies.campaign.run_campaign`: ``runs.parquet``,
  ``campaign.json``, the campaign figures), so ``spaceslew robustness --samples N``
  writes the ``runs.parquet`` of the equivalent ``spaceslew campaign`` spec; or
* a grid (:func:`grid_plants`): every combination of ``{1 - d, 1, 1 + d}``
  (27 plants, the corners of the box included), run by :func:`study`.

(:func:`monte_carlo_plants` is an independent uniform sampler of the same box, seeded by
``numpy.random.default_rng(seed)``, for other studies.)

For each law the distribution over the plants of the settle time (and its ratio to the
plant's own rigid-body minimum time, eq 10) and of the residual elastic energy is
summarised by its median, 90th percentile and maximum, with the final |error| (what a run
that never settles is left with). A run that never settles counts
as infinitely slow and energetic; the statistics are order statistics (no
interpolation), so they stay defined (``inf``) when such runs are among them.

On the modal and MuJoCo plants the runs go as batches, one per law (the campaign's chunks,
or :func:`spaceslew.studies.batched.batch_metrics` for the grid); on the rotating modal
plant, which has no batch form, in parallel over the machine's cores
(:func:`spaceslew.studies.parallel.run_parallel`), on the same draws.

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
from pathlib import Path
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


# --- Monte Carlo: a campaign preset -------------------------------------------------------

#: What a Monte Carlo study writes beside its own document: the campaign's outputs.
CAMPAIGN_OUTPUTS = ("runs.parquet", "campaign.json", "figures")


def dispersion_tables(dispersion: Mapping[str, float] = DISPERSION) -> dict[str, Any]:
    """The ``[dispersions]`` of the campaign spec: each parameter uniform, relative ``d``."""
    return {name: {"kind": "uniform", "relative": d} for name, d in dispersion.items()}


def campaign_groups(entries: Sequence[Entry]) -> list[list[Entry]]:
    """The entries cut into campaigns, in order: in one campaign each registered law
    appears once and one ``[settings]`` table gives every law exactly its entry's
    settings (a campaign's law takes the keys of that table it knows)."""
    groups: list[list[Entry]] = []
    for entry in entries:
        for group in groups:
            if _fits(group, entry):
                group.append(entry)
                break
        else:
            groups.append([entry])
    return groups


def _merged(group: Sequence[Entry]) -> dict[str, Any]:
    merged: dict[str, Any] = {}
    for entry in group:
        merged |= dict(entry.settings)
    return merged


def _fits(group: Sequence[Entry], entry: Entry) -> bool:
    from spaceslew.control.registry import law_entry

    if entry.law in {e.law for e in group}:
        return False
    together = [*group, entry]
    merged = _merged(together)
    if any(merged[k] != v for e in together for k, v in e.settings.items()):
        return False
    taken = {e.label: law_entry(e.law).settings for e in together}
    return all({k: v for k, v in merged.items() if k in taken[e.label]} == dict(e.settings)
               for e in together)  # fmt: skip


def campaign_document(
    base: Scenario, entries: Sequence[Entry], samples: int, seed: int, angle_deg: float,
    dispersion: Mapping[str, float] = DISPERSION,
) -> dict[str, Any]:  # fmt: skip
    """The campaign spec (as its TOML document, :mod:`spaceslew.studies.campaign_spec`) of
    ``entries`` (one campaign: :func:`campaign_groups`) flown from ``base``'s nominal
    spacecraft, hardware and discretisation on ``samples`` dispersed plants, a rest-to-rest
    slew of ``angle_deg`` (``base``'s initial error, in degrees)."""
    from spaceslew.params import DEFAULT_SPACECRAFT, IDEAL_HARDWARE

    if not math.isclose(-math.radians(angle_deg), base.initial_error, rel_tol=1e-12):
        raise ParameterError(
            f"angle_deg = {angle_deg!r} is not the base's slew "
            f"({-math.degrees(base.initial_error)!r} deg)"
        )
    table: dict[str, Any] = {
        "samples": samples, "seed": seed, "plant": base.plant,
        "law": [e.law for e in entries], "angle_deg": angle_deg,
        "control_dt": base.control_dt, "modal_method": base.modal_method,
    }  # fmt: skip
    if base.n_segments is not None:
        table["n_segments"] = base.n_segments
    if base.duration is not None:
        table["duration"] = base.duration
    document: dict[str, Any] = {"campaign": table, "settings": _merged(entries)}
    if base.design_params != DEFAULT_SPACECRAFT:
        document["spacecraft"] = base.design_params.to_dict()
    for part, values in base.hardware.to_dict().items():
        if getattr(base.hardware, part) != getattr(IDEAL_HARDWARE, part):
            document[part] = values
    document["dispersions"] = dispersion_tables(dispersion)
    return document


def monte_carlo_study(
    base: Scenario, entries: Sequence[Entry], samples: int, seed: int,
    angle_deg: float | None = None, out: str | Path | None = None,
    workers: int | None = None, progress: bool = True,
) -> RobustnessStudy:  # fmt: skip
    """Every entry on ``samples`` plants drawn by the campaign spec of
    :func:`campaign_document` (``angle_deg`` default: ``base``'s), run as campaigns
    (one per :func:`campaign_groups` group). With ``out``, each campaign's
    :data:`CAMPAIGN_OUTPUTS` are written into ``out`` (one campaign) or into
    ``out/<label>+<label>...`` (several). A plant without a batch form flies the same
    draws through :func:`study`. The estimated wall time is checked first
    (:func:`check_cost`)."""
    from spaceslew.studies.campaign_spec import CAMPAIGN_PLANTS, spec_from_document

    angle = -math.degrees(base.initial_error) if angle_deg is None else angle_deg
    check_cost(base, entries, samples, workers)
    groups = campaign_groups(entries)
    if base.plant not in CAMPAIGN_PLANTS:
        document = campaign_document(base.with_(plant="modal"), entries[:1], samples, seed, angle)
        spec = spec_from_document(document)
        plants = [spec.spacecraft_of(spec.draw(i)) for i in range(samples)]
        return study(base, plants, entries, workers, progress)
    found: dict[str, list[Sample]] = {}
    for group in groups:
        document = campaign_document(base, group, samples, seed, angle)
        spec = spec_from_document(document).with_overrides(force=base.force)
        where = None if out is None else Path(out)
        if where is not None and len(groups) > 1:
            where = where / "+".join(e.label for e in group)
        found |= _campaign_samples(spec, group, where, progress)
    samples_in_order = [s for e in entries for s in found[e.label]]
    return RobustnessStudy(samples_in_order, [e.label for e in entries], base.design_params)


def _campaign_samples(
    spec: Any, group: Sequence[Entry], out: Path | None, progress: bool
) -> dict[str, list[Sample]]:
    """Run ``spec``: with ``out``, the whole campaign (in a scratch directory, its outputs
    copied to ``out``); without, its chunks alone (the same rows, no files)."""
    import pandas as pd

    from spaceslew.studies.campaign import RUNS_FILE, check_campaign, run_campaign, run_chunk

    # The study's cost was checked by check_cost (the command does it before the draws);
    # the campaign's own estimate is not applied twice.
    if out is None:
        duration, _ = check_campaign(spec, force=True)
        chunks = [
            (law, start, min(start + spec.chunk, spec.samples))
            for law in spec.laws
            for start in range(0, spec.samples, spec.chunk)
        ]
        runs = pd.concat([run_chunk(spec, *chunk, duration)[0] for chunk in chunks])
    else:
        import shutil
        import tempfile

        with tempfile.TemporaryDirectory(prefix="spaceslew-robustness-") as scratch:
            directory = Path(scratch) / "campaign"
            run_campaign(spec, directory, progress=progress, force=True)
            runs = pd.read_parquet(directory / RUNS_FILE)
            out.mkdir(parents=True, exist_ok=True)
            for name in CAMPAIGN_OUTPUTS:
                source = directory / name
                copy = shutil.copytree if source.is_dir() else shutil.copyfile
                copy(source, out / name)
    return {entry.label: _samples_of(spec, entry, runs) for entry in group}


def _samples_of(spec: Any, entry: Entry, runs: Any) -> list[Sample]:
    from spaceslew.sim.batch_loop import METRIC_KEYS

    rows = runs[runs["law"] == entry.law].sort_values("index")
    samples = []
    for row in rows.itertuples(index=False):
        values = row._asdict()
        plant = spec.spacecraft_of({p: float(values[p]) for p in spec.parameters})
        samples.append(Sample(entry.label, plant, {k: _metric(values[k]) for k in METRIC_KEYS}))
    return samples


def _metric(value: Any) -> float | int | None:
    """A runs.parquet cell as in ``summary.json``: an int, a float, or None for NaN."""
    if isinstance(value, (int, np.integer)):
        return int(value)
    return None if math.isnan(value) else float(value)
