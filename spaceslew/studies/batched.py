"""Many single-run scenarios evaluated as batches: :func:`batch_metrics`.

The studies that fly one law on many plants (robustness) or many settings of one law on
one plant (tune) hand their :class:`~spaceslew.sim.scenario.Scenario` list here instead
of running it scenario by scenario. Scenarios that differ only in the plant's spacecraft,
the initial error and rate, the target acceleration and the law's numeric settings form
one group; each group runs as batches of at most ``chunk`` runs
(:func:`spaceslew.sim.batch_run.run_group`, as a campaign's chunks do). The result is each
scenario's ``summary.json`` metrics, as :meth:`SlewResult.metrics` gives them (None for
a run that never settled), equal to the single-run path's to round-off (the batch and the
single plants agree to 1e-9, ``tests/test_campaign.py``). Plants without a batch form
(``modal-rotating``) fall back to :func:`spaceslew.studies.parallel.run_parallel`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from spaceslew.errors import is_number
from spaceslew.sim.batch_run import BatchRuns, run_group
from spaceslew.sim.plant_registry import BATCH_PLANTS, plant_entry
from spaceslew.sim.plant_registry import build_batch_plant as batch_plant
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import check_before_build, default_duration
from spaceslew.studies.parallel import run_parallel, simulate_metrics

__all__ = ["BATCH_PLANTS", "DEFAULT_BATCH", "batch_metrics", "batch_plant"]

#: Runs per batch.
DEFAULT_BATCH = 256


def _group_key(scenario: Scenario, duration: float) -> tuple:
    """What the runs of one batch share: the plant and every option it takes (its
    registry entry's), the law and its non-numeric settings, the design, the period."""
    fixed = repr(sorted((k, v) for k, v in scenario.settings.items() if not is_number(v)))
    options = sorted(plant_entry(scenario.plant).options_of(scenario).items())
    return (
        duration, scenario.plant, tuple(options), scenario.law,
        tuple(sorted(scenario.settings)), fixed, scenario.design_params, scenario.control_dt,
    )  # fmt: skip


def _run_group(group: Sequence[Scenario], duration: float, threads: int | None) -> list[dict]:
    runs = BatchRuns(
        [s.spacecraft for s in group], [s.hardware for s in group],
        [dict(s.settings) for s in group], np.array([s.initial_error for s in group]),
        np.array([s.initial_error_rate for s in group]),
        np.array([s.target_acceleration for s in group]),
    )  # fmt: skip
    outcome = run_group(group[0], runs, duration, threads)
    rows = []
    for i in range(len(group)):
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
            duration = key[0]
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
