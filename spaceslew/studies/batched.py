"""Many single-run scenarios evaluated as batches: :func:`batch_metrics`.

The studies that fly one law on many plants (robustness) or many settings of one law on
one plant (tune) hand their :class:`~spaceslew.sim.scenario.Scenario` list here instead
of running it scenario by scenario. Scenarios that differ only in the plant's spacecraft,
the initial error and rate, the target acceleration and the law's numeric settings form
one group; each group runs as batches of at most ``chunk`` runs (one batch plant, one
batch controller, :func:`spaceslew.sim.batch_loop.run_batch`). The result is each
scenario's ``summary.json`` metrics, as :meth:`SlewResult.metrics` gives them (None for
a run that never settled), equal to the single-run path's to round-off (the batch and the
single plants agree to 1e-9, ``tests/test_campaign.py``). Plants without a batch form
(``modal-rotating``) fall back to :func:`spaceslew.studies.parallel.run_parallel`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.params import Hardware
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.cost import batch_run_cost, check_cost, wall_limit_s
from spaceslew.sim.loop import control_steps
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import check_before_build, default_duration
from spaceslew.studies.parallel import run_parallel, simulate_metrics

__all__ = ["BATCH_PLANTS", "DEFAULT_BATCH", "batch_metrics", "batch_plant"]

#: Plants with a batch form.
BATCH_PLANTS = ("modal", "mujoco")
#: Runs per batch.
DEFAULT_BATCH = 256


def _group_key(scenario: Scenario, duration: float) -> tuple:
    fixed = repr(sorted((k, v) for k, v in scenario.settings.items() if not _is_number(v)))
    return (
        scenario.plant, scenario.law, tuple(sorted(scenario.settings)), fixed,
        scenario.design_params, scenario.n_segments, duration, scenario.control_dt,
        scenario.modal_method,
    )  # fmt: skip


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def batch_plant(
    template: Scenario, crafts: Sequence[Any], hardware: Sequence[Any], e0: Any, rate0: Any,
    threads: int | None, basis: Any, control_steps: int,
) -> Any:  # fmt: skip
    """The batch plant of runs flying ``crafts`` with ``hardware`` from ``e0``, ``rate0``
    (rad, rad/s per run), discretised as ``template`` says (plant, control period,
    segments, modal method). Every hardware part goes to the plant, one per run (an ideal
    part builds nothing there). A MuJoCo batch's costliest run is checked once built, as a
    single run is (damping can shorten the timestep; ``template.force`` lifts the wall-time
    limit), for ``control_steps`` periods."""
    parts = {part: [getattr(h, part) for h in hardware] for part in Hardware.TABLES}
    if template.plant != "mujoco":
        return BatchModalPlant(
            crafts, e0, rate0, template.control_dt, template.modal_method, basis=basis, **parts
        )
    from spaceslew.sim.batch_mujoco import BatchMujocoPlant

    plant = BatchMujocoPlant(
        crafts, e0, rate0, template.control_dt, template.n_segments, threads, **parts
    )
    check_cost(batch_run_cost(plant, control_steps), wall_limit_s(template.force))
    return plant


def _plant(group: Sequence[Scenario], threads: int | None, basis: Any, steps: int) -> Any:
    e0 = np.array([s.initial_error for s in group])
    rate0 = np.array([s.initial_error_rate for s in group])
    crafts, hardware = [s.spacecraft for s in group], [s.hardware for s in group]
    return batch_plant(group[0], crafts, hardware, e0, rate0, threads, basis, steps)


def _run_group(group: Sequence[Scenario], duration: float, threads: int | None) -> list[dict]:
    first = group[0]
    n = len(group)
    design = first.design_params
    controller = build_batch_controller(
        first.law, [design] * n, [dict(s.settings) for s in group], first.control_dt,
        [s.hardware.sensors for s in group],
    )  # fmt: skip
    target = Target(acceleration=np.array([s.target_acceleration for s in group]))
    basis = build_modal_model(design) if controller.needs_modal_state else None
    inertia = np.array([s.spacecraft.total_inertia for s in group])
    plant = _plant(group, threads, basis, control_steps(duration, first.control_dt))
    outcome = run_batch(
        plant, controller, target, duration, design.max_torque, inertia, basis=basis
    )
    rows = []
    for i in range(n):
        row: dict[str, Any] = {}
        for key, values in outcome.metrics.items():
            value = values[i]
            if values.dtype.kind == "i":
                row[key] = int(value)
            else:
                row[key] = None if np.isnan(value) else float(value)
        rows.append(row)
    return rows


def batch_metrics(
    scenarios: Sequence[Scenario], chunk: int = DEFAULT_BATCH, threads: int | None = None
) -> list[dict[str, Any]]:
    """Each scenario's metrics, in order, the batchable ones run as batches (module doc)."""
    from threadpoolctl import threadpool_limits

    results: list[Any] = [None] * len(scenarios)
    groups: dict[tuple, list[int]] = {}
    loose = []
    for index, scenario in enumerate(scenarios):
        check_before_build(scenario)  # the single-run path's refusals, before any batch
        if scenario.plant not in BATCH_PLANTS:
            loose.append(index)
            continue
        duration = scenario.duration or default_duration(scenario)
        groups.setdefault(_group_key(scenario, duration), []).append(index)
    with threadpool_limits(1):
        for key, indices in groups.items():
            duration = key[6]
            for start in range(0, len(indices), chunk):
                part = indices[start : start + chunk]
                rows = _run_group([scenarios[i] for i in part], duration, threads)
                for i, row in zip(part, rows, strict=True):
                    results[i] = row
    if loose:
        metrics = run_parallel([scenarios[i] for i in loose], simulate_metrics, label="runs")
        for i, row in zip(loose, metrics, strict=True):
            results[i] = row
    return results
