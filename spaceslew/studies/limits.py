"""The physical limit and every law against it: ``spaceslew limits``.

For one spacecraft and rest-to-rest slew, every law of :func:`limit_entries` (the rigid
minimum time, the time-optimal profiles of 1, 2 and 3 flexible modes, the robust
time-optimal one, the ZV, ZVD and EI shaped bang-bang, the terminal LQR, the paper's
smooth law with the Fig 3, Fig 4 and tuned settings, and the tracked time-optimal law) is
run on the modal AND the MuJoCo plant, and on modal plants whose flexible frequencies are
off by ``x`` (:func:`detuned`: EI scaled by ``(1 + x)^2``, which scales every flexible
frequency by exactly ``1 + x`` and leaves the mode shapes and modal gains unchanged, since
the stiffness matrix is proportional to EI and the hub has none). Per law:

* ``design_time``: s, the planned manoeuvre's duration for the laws that plan one (the
  open-loop profiles, the tracked law), else None; and its ratio to ``t_rigid`` (eq 10).
* per plant: the settle time (:data:`~spaceslew.sim.results.SETTLE_RULE`) and its ratio
  to ``t_rigid``, and the residual elastic energy: at the settle time, or at the end of
  the run if the hub never settles (then ``settled`` is false), with its ratio to the
  rigid bang-bang profile's on the same plant (the ``rigid`` row: :data:`REFERENCE`).
* ``width_pct``: the robustness width, the band ``[lower, upper]`` (%) of frequency error
  about 0 in which the residual energy on the detuned modal plant stays below
  :data:`THRESHOLD` (5 %) of the rigid bang-bang's on the nominal modal plant; crossings
  interpolated linearly in ``sqrt(energy)`` between the sweep's points, clipped at the
  sweep's ends.

The runs go as batches (:func:`sweep_metrics`): each law's sweep on the modal plant is one
batch of :func:`spaceslew.studies.batched.batch_metrics` (the campaign's batch closed loop;
one controller per run for a law whose batch form is looped), and so is its nominal
MuJoCo run; the batches are spread over the cores by
:func:`spaceslew.studies.parallel.run_parallel`. A batch's runs are element-wise, so the
numbers are those of the single runs (``tests/test_limits.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from spaceslew.control.base import Measurement, Target
from spaceslew.control.registry import build_controller
from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams
from spaceslew.sim.plant_registry import plant_entry
from spaceslew.sim.results import SETTLE_RULE, format_metric
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import default_duration
from spaceslew.studies.batched import BATCH_PLANTS, batch_metrics
from spaceslew.studies.compare import SHAPER_MODES, Entry, default_entries
from spaceslew.studies.defaults import LIMITS_MAX_ERROR_PCT, LIMITS_STEP_PCT
from spaceslew.studies.parallel import run_parallel, simulate_metrics

#: The row whose residual energy is the reference: the rigid bang-bang profile (open loop).
REFERENCE = "rigid"
#: Residual energy that bounds the robustness width, relative to the reference's.
THRESHOLD = 0.05
#: %, the sensitivity sweep: frequency errors from -MAX to +MAX in steps of STEP.
DEFAULT_MAX_ERROR_PCT = LIMITS_MAX_ERROR_PCT
DEFAULT_STEP_PCT = LIMITS_STEP_PCT
PLANTS = ("modal", "mujoco")
#: The plant the frequency-error sweep (the robustness width) runs on: the reference model.
SWEEP_PLANT = "modal"


def limit_entries(tuned: Mapping[str, Any] | None = None) -> list[Entry]:
    """The rows, the reference first: rigid, time-optimal 1-3, robust, ZV, ZVD, EI, LQR,
    smooth (Fig 3, Fig 4, tuned), the tracked and the adaptive time-optimal laws."""
    compared = {e.label: e for e in default_entries(tuned)}
    rows = [Entry(REFERENCE, "time-optimal", {"n_modes": 0})]
    rows += [Entry(f"time-optimal-{n}", "time-optimal", {"n_modes": n}) for n in (1, 2, 3)]
    rows.append(compared["robust-time-optimal"])
    rows += [compared["zv"], compared["zvd"], Entry("ei", "ei", {"n_modes": SHAPER_MODES})]
    labels = ("lqr-modal", "smooth-fig3", "smooth-fig4", "smooth-tuned", "tracked-time-optimal",
              "adaptive-time-optimal")  # fmt: skip
    return rows + [compared[label] for label in labels]


def detuned(spacecraft: SpacecraftParams, frequency_error: float) -> SpacecraftParams:
    """``spacecraft`` with every flexible frequency times ``1 + frequency_error``."""
    if not frequency_error > -1.0:
        raise ParameterError(f"frequency_error must be > -1 (relative), got {frequency_error!r}")
    rigidity = spacecraft.flexural_rigidity * (1.0 + frequency_error) ** 2
    return replace(spacecraft, flexural_rigidity=rigidity)


def sweep_errors(max_error_pct: float, step_pct: float) -> list[float]:
    """%, ``-max .. +max`` in ``step`` (0 included; ``max`` a multiple of ``step``)."""
    if not 0.0 < step_pct <= max_error_pct < 100.0:
        raise ParameterError(
            f"need 0 < step <= max error < 100 %, got step {step_pct!r} %, max {max_error_pct!r} %"
        )
    n = int(round(max_error_pct / step_pct))
    if not math.isclose(n * step_pct, max_error_pct):
        raise ParameterError(f"max error {max_error_pct} % is not a multiple of {step_pct} %")
    return [k * step_pct for k in range(-n, n + 1)]


def residual_energy(metrics: Mapping[str, Any]) -> float:
    """J, the elastic energy at the settle time, or at the end if never settled."""
    settled = metrics["residual_elastic_energy"]
    return float(metrics["final_elastic_energy"] if settled is None else settled)


def design_time(entry: Entry, base: Scenario) -> float | None:
    """s, the manoeuvre the law plans for ``base``'s slew (None: no planned duration)."""
    law = build_controller(
        entry.law, base.design_params, entry.settings, base.control_dt, base.hardware.sensors
    )
    if not hasattr(law, "manoeuvre_time"):
        return None
    law.plan(0.0, Measurement(base.initial_error, base.initial_error_rate), Target())
    return float(law.manoeuvre_time)


def width(errors_pct: Sequence[float], ratios: Sequence[float], threshold: float) -> list[float]:
    """%, ``[lower, upper]``: where ``ratios`` (at ``errors_pct``, 0 included) first reach
    ``threshold`` on each side of 0, interpolated linearly in the amplitude ``sqrt(ratio)``
    (linear in the error near a simple zero); ``[0, 0]`` if reached at 0."""
    x, r = np.asarray(errors_pct, dtype=float), np.sqrt(np.asarray(ratios, dtype=float))
    threshold = math.sqrt(threshold)
    centre = int(np.flatnonzero(x == 0.0)[0])
    if r[centre] >= threshold:
        return [0.0, 0.0]
    ends = []
    for direction in (-1, 1):
        index = centre
        while 0 <= index + direction < x.size and r[index + direction] < threshold:
            index += direction
        if not 0 <= index + direction < x.size:
            ends.append(float(x[index]))
            continue
        a, b = index, index + direction
        fraction = (threshold - r[a]) / (r[b] - r[a])
        ends.append(float(x[a] + fraction * (x[b] - x[a])))
    return ends


@dataclass(frozen=True)
class LimitsStudy:
    """The metrics of every run, by row label."""

    base: Scenario
    entries: list[Entry]
    design_times: dict[str, float | None]
    nominal: dict[str, dict[str, Mapping[str, Any]]]  # plant -> label -> metrics
    errors_pct: list[float]
    sweep: dict[str, list[Mapping[str, Any]]]  # label -> metrics per error (modal)

    @property
    def t_rigid(self) -> float:
        """s, eq (10) on the nominal spacecraft."""
        return float(self.nominal["modal"][REFERENCE]["t_rigid"])

    def reference_energy(self, plant: str) -> float:
        """J, the rigid bang-bang profile's residual elastic energy on ``plant``."""
        return residual_energy(self.nominal[plant][REFERENCE])

    def sensitivity(self, label: str) -> list[float]:
        """The row's residual energy on the detuned modal plants over the reference's."""
        reference = self.reference_energy("modal")
        return [residual_energy(m) / reference for m in self.sweep[label]]

    def row(self, entry: Entry) -> dict[str, Any]:
        """One row of the table (JSON-ready)."""
        time = self.design_times[entry.label]
        document: dict[str, Any] = {
            "law": entry.label,
            "registered_law": entry.law,
            "settings": dict(entry.settings),
            "design_time": time,
            "design_time_ratio": None if time is None else time / self.t_rigid,
        }
        for plant, runs in self.nominal.items():
            m = runs[entry.label]
            settle, energy = m["settle_time"], residual_energy(m)
            document[plant] = {
                "settle_time": settle,
                "settle_time_ratio": None if settle is None else settle / float(m["t_rigid"]),
                "settled": settle is not None,
                "residual_energy": energy,
                "residual_energy_ratio": energy / self.reference_energy(plant),
            }
        document["width_pct"] = width(self.errors_pct, self.sensitivity(entry.label), THRESHOLD)
        return document

    def as_dict(self) -> dict[str, Any]:
        """The whole study: the table, the sweep, the definitions."""
        return {
            "angle_deg": -math.degrees(self.base.initial_error),
            "spacecraft": self.base.design_params.to_dict(),
            "t_rigid": self.t_rigid,
            "reference": REFERENCE,
            "reference_energy": {plant: self.reference_energy(plant) for plant in self.nominal},
            "threshold": THRESHOLD,
            "settle_rule": SETTLE_RULE,
            "rows": [self.row(e) for e in self.entries],
            "frequency_errors_pct": list(self.errors_pct),
            "sensitivity": {e.label: self.sensitivity(e.label) for e in self.entries},
        }


def limits(
    base: Scenario,
    entries: Sequence[Entry] | None = None,
    errors_pct: Sequence[float] | None = None,
    plants: Sequence[str] = PLANTS,
    workers: int | None = None,
    progress: bool = True,
) -> LimitsStudy:
    """Run every entry on each of ``plants`` and on the detuned modal plants.

    ``base`` gives the spacecraft (the design of every law), the slew and the
    discretisation; its plant is ignored. ``errors_pct`` must contain 0 (default
    :func:`sweep_errors` of the defaults); ``plants`` must contain ``"modal"``.
    """
    entries = list(entries or limit_entries())
    if not entries or entries[0].label != REFERENCE:
        raise ParameterError(f"the first entry must be {REFERENCE!r} (the energy reference)")
    errors = list(errors_pct or sweep_errors(DEFAULT_MAX_ERROR_PCT, DEFAULT_STEP_PCT))
    if 0.0 not in errors or SWEEP_PLANT not in plants:
        raise ParameterError("the sweep must include 0 % and the plants the modal one")
    nominal = base.design_params
    _check_cost(base, entries, plants, len(errors), workers)
    cases = [(plant, 0.0) for plant in plants] + [(SWEEP_PLANT, x) for x in errors if x != 0.0]
    jobs = [
        (case, entry, base.with_(plant=case[0], spacecraft=detuned(nominal, case[1] / 100.0)))
        for case in cases
        for entry in entries
    ]
    scenarios = [
        scenario.with_(design=nominal, law=entry.law, settings=dict(entry.settings))
        for _, entry, scenario in jobs
    ]
    metrics = sweep_metrics(scenarios, workers, "limits", progress)
    by_case: dict[tuple[str, float], dict[str, Mapping[str, Any]]] = {}
    for (case, entry, _), m in zip(jobs, metrics, strict=True):
        by_case.setdefault(case, {})[entry.label] = m
    sweep = {e.label: [by_case[(SWEEP_PLANT, x)][e.label] for x in errors] for e in entries}
    return LimitsStudy(
        base,
        entries,
        {e.label: design_time(e, base) for e in entries},
        {plant: by_case[(plant, 0.0)] for plant in plants},
        errors,
        sweep,
    )


def _batch_order(scenario: Scenario) -> tuple:
    """What one batch of :func:`sweep_metrics` shares: plant, law and settings."""
    return (scenario.plant, scenario.law, repr(sorted(scenario.settings.items())))


def sweep_metrics(
    scenarios: Sequence[Scenario], workers: int | None, label: str, progress: bool
) -> list[dict[str, Any]]:
    """Each scenario's metrics, in order: the scenarios of one plant, law and settings
    form one batch (:func:`~spaceslew.studies.batched.batch_metrics`); a plant without a
    batch form, and a law reading the modal state on MuJoCo, run one by one. The jobs run
    over ``workers`` processes, the longest first (:func:`_job_cost_s`)."""
    groups: dict[tuple, list[int]] = {}
    for index, scenario in enumerate(scenarios):
        alone = scenario.plant not in BATCH_PLANTS or _modal_state_on_mujoco(scenario)
        key = ("alone", index) if alone else _batch_order(scenario)
        groups.setdefault(key, []).append(index)
    jobs = [(key[0] != "alone", [scenarios[i] for i in batch]) for key, batch in groups.items()]
    order = sorted(range(len(jobs)), key=lambda k: -_job_cost_s(jobs[k]))
    jobs = [jobs[k] for k in order]
    batches = [list(groups.values())[k] for k in order]
    found = run_parallel(jobs, _metrics_job, workers, label, progress, _job_note, unit="group")
    results: list[Any] = [None] * len(scenarios)
    for batch, rows in zip(batches, found, strict=True):
        for i, row in zip(batch, rows, strict=True):
            results[i] = row
    return results


def _job_cost_s(job: tuple[bool, list[Scenario]]) -> float:
    """s, a job's estimated wall time: a modal batch at the campaign's per-law cost of a
    run's control step, any other run at its single-run estimate."""
    from spaceslew.sim.loop import control_steps
    from spaceslew.sim.study_cost import scenario_wall_s
    from spaceslew.studies.campaign_cost import (
        LAW_RUN_STEP_COST_S,
        UNKNOWN_LAW_RUN_STEP_COST_S,
    )

    batched, scenarios = job
    first = scenarios[0]
    if not batched or plant_entry(first.plant).structure_cost is not None:
        return sum(scenario_wall_s(s) for s in scenarios)
    steps = control_steps(first.duration or default_duration(first), first.control_dt)
    return len(scenarios) * steps * LAW_RUN_STEP_COST_S.get(first.law, UNKNOWN_LAW_RUN_STEP_COST_S)


def _metrics_job(job: tuple[bool, list[Scenario]]) -> list[dict[str, Any]]:
    batched, scenarios = job
    return batch_metrics(scenarios) if batched else [simulate_metrics(s) for s in scenarios]


def _modal_state_on_mujoco(scenario: Scenario) -> bool:
    """Whether the run is a law reading the modal state on a plant whose batch form does not
    report it (MuJoCo: only its single plant projects onto the modes)."""
    entry = plant_entry(scenario.plant)
    if entry.batch is None or entry.batch_modal_state:
        return False
    from spaceslew.control.registry import law_entry

    needs = getattr(law_entry(scenario.law), "needs_modal_state", None)
    if needs is None:  # a registry without the fact: the law itself says
        controller = build_controller(
            scenario.law, scenario.design_params, scenario.settings, scenario.control_dt
        )
        needs = controller.needs_modal_state
    return bool(needs)


def _job_note(job: tuple[bool, list[Scenario]]) -> str:
    first = job[1][0]
    return f"{first.law} on {first.plant} ({len(job[1])} runs)"


# --- the table -------------------------------------------------------------------------------


def _check_cost(
    base: Scenario, entries: Sequence[Entry], plants: Sequence[str], n_errors: int,
    workers: int | None,
) -> None:  # fmt: skip
    """The study's estimated wall time, from one run per plant and entry, before the
    sweep's scenarios are built (:func:`spaceslew.sim.study_cost.check_study_cost`; the
    modal runs costed as in a batch, one batch per plant and entry over the workers)."""
    from spaceslew.sim.study_cost import check_study_cost
    from spaceslew.studies.parallel import default_workers

    sample = [
        base.with_(plant=plant, design=base.design_params, law=e.law, settings=dict(e.settings))
        for plant in plants
        for e in entries
    ]
    weights = [n_errors if s.plant == SWEEP_PLANT else 1 for s in sample]
    processes = workers or default_workers(len(sample))
    check_study_cost(sample, processes, "limits", weights=weights, batched=True)


def table_rows(document: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    """The printed table's header (units in it) and cells, from :meth:`LimitsStudy.as_dict`."""
    plants = [p for p in PLANTS if p in document["reference_energy"]]
    head = ["law", "T (s)", "T/t_rigid"]
    for plant in plants:
        head += [f"settle {plant} (s)", "/t_rigid", f"E {plant} (J)", "/E_rigid"]
    head.append("width (%)")
    body = []
    for row in document["rows"]:
        planned = row["design_time"] is not None
        cells = [row["law"], f"{row['design_time']:.3f}" if planned else "-"]
        cells.append(f"{row['design_time_ratio']:.4f}" if planned else "-")
        for plant in plants:
            p = row[plant]
            cells += [
                format_metric(p["settle_time"], "{:.3f}"),
                format_metric(p["settle_time_ratio"], "{:.3f}"),
            ]
            cells += [f"{p['residual_energy']:.2e}", f"{p['residual_energy_ratio']:.1e}"]
        lower, upper = row["width_pct"]
        cells.append(f"{lower:+.1f}/{upper:+.1f}")
        body.append(cells)
    return head, body


def format_table(document: Mapping[str, Any]) -> str:
    """An aligned text table and its definitions."""
    head, body = table_rows(document)
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    lines = []
    for cells in [head, *body]:
        padded = [cells[0].ljust(widths[0])]
        padded += [c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        lines.append("  ".join(padded))
    lines.insert(1, "  ".join("-" * w for w in widths))
    errors = document["frequency_errors_pct"]
    lines.append(
        f"t_rigid = {document['t_rigid']:.3f} s (eq 10). T: the planned manoeuvre (open-loop "
        f"and tracked laws). Settled: {SETTLE_RULE}. E: elastic energy at the settle time "
        f"(at the end of the run if never settled), E_rigid: the rigid bang-bang profile's. "
        f"Width: frequency error keeping E below {document['threshold']:g} E_rigid on the "
        f"modal plant (swept {errors[0]:+g} .. {errors[-1]:+g} %, step "
        f"{errors[1] - errors[0]:g} %)."
    )
    return "\n".join(lines)
