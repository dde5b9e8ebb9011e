"""Run a campaign in chunks: ``runs.parquet``, ``campaign.json``, figures; restartable.

The runs of each law are cut into chunks of ``spec.chunk`` consecutive indices, drawn
lazily (a campaign of 10^8 runs starts at once); a chunk is one batch (:func:`run_chunk`,
through :func:`spaceslew.sim.batch_run.run_group`, as the batched studies' groups are)
and its rows are written at once to
``DIR/chunks/<law>/<start>-<stop>.parquet``, through
:class:`~spaceslew.studies.campaign_store.CampaignStore` (every file listed with its
SHA-256 in ``DIR/manifest.json``). Restarting with the same ``DIR`` runs only the chunks
missing, corrupt or changed (each named); the final ``runs.parquet`` holds each
(law, index) once. Every run's numbers are element-wise in its batch, so the rows do not
depend on the chunk size, the thread count or where a chunk ran.

Before anything is written: the single-run rules over every corner of the dispersed
ranges (:mod:`~spaceslew.studies.campaign_checks`, on reading the spec), the nominal run
of every law, and the estimated wall time (:mod:`~spaceslew.studies.campaign_cost`;
above 10 min refused unless ``force``).

Chunks run in this process (``scheduler=None``), on a Dask ``LocalCluster``
(``"local"``), or on an existing Dask distributed cluster (its scheduler address), every
cluster fault one line (:mod:`~spaceslew.studies.dask_pool`).
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from spaceslew.control.rigid import arc_times
from spaceslew.errors import ParameterError
from spaceslew.io.run_dir import output_lock, resolve_out
from spaceslew.sim.batch_loop import METRIC_KEYS
from spaceslew.sim.batch_run import BatchRuns, run_group
from spaceslew.sim.loop import control_steps, package_versions
from spaceslew.sim.plant_registry import plant_entry
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import DURATION_FACTOR, DURATION_MARGIN_S
from spaceslew.sim.simulate import check_before_build, check_sampled_law
from spaceslew.studies.campaign_cost import check_campaign_cost
from spaceslew.studies.campaign_spec import CampaignSpec
from spaceslew.studies.campaign_store import CampaignStore
from spaceslew.studies.dask_pool import (
    DEFAULT_TIMEOUT_S,
    check_address,
    check_timeout,
    probe,
    run_on_cluster,
)

__all__ = [
    "CAMPAIGN_FILE",
    "RUNS_FILE",
    "campaign_duration",
    "check_campaign",
    "run_campaign",
    "run_chunk",
]

RUNS_FILE = "runs.parquet"
CAMPAIGN_FILE = "campaign.json"


def campaign_duration(spec: CampaignSpec) -> float:
    """s, the common run length: ``spec.duration``, else the longest run's default
    (DURATION_FACTOR * t_rigid + DURATION_MARGIN_S on the design's I and u0), over every
    corner of the dispersed initial error and rate (t_rigid grows with both moduli)."""
    if spec.duration is not None:
        return spec.duration
    state = ("initial_error", "initial_error_rate")
    ranges = []
    for name in state:
        nominal = spec.initial[name]
        found = [d for d in spec.dispersions if d.parameter == name]
        bounds = found[0].bounds(nominal) if found else (nominal, nominal)
        if not all(math.isfinite(b) for b in bounds):
            raise ParameterError(
                f"[dispersions.{name}] ({found[0].kind}) is unbounded, so no run is the "
                "longest: give [campaign] duration, or use kind = 'truncnormal'"
            )
        ranges.append(bounds)
    errors, rates = (np.array(v) for v in zip(*itertools.product(*ranges), strict=True))
    design = spec.design
    t_rigid = arc_times(errors, rates, design.total_inertia, design.max_torque, 0.0)[2]
    return float(DURATION_FACTOR * np.max(t_rigid) + DURATION_MARGIN_S)


def run_chunk(
    spec: CampaignSpec, law: str, start: int, stop: int, duration: float,
    threads: int | None = None, keep: int = 0,
) -> tuple[pd.DataFrame, list[tuple[int, dict, np.ndarray]]]:  # fmt: skip
    """Runs ``start`` .. ``stop - 1`` of ``law`` as one batch: their rows, and the full
    series of those with index < ``keep`` as ``(index, series, coordinates)``."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        indices = range(start, stop)
        values = [spec.draw(i) for i in indices]
        draws = {p: np.array([v[p] for v in values]) for p in spec.parameters}
        crafts = [spec.spacecraft_of(v) for v in values]
        n = len(crafts)
        initial = {
            name: draws.get(name, np.full(n, spec.initial[name]))
            for name in ("initial_error", "initial_error_rate")
        }
        runs = BatchRuns(
            crafts, [spec.hardware_of(i, v) for i, v in zip(indices, values, strict=True)],
            [spec.law_settings(law)] * n, initial["initial_error"],
            initial["initial_error_rate"],
            draws.get("target_acceleration", spec.initial["target_acceleration"]),
        )  # fmt: skip
        template = spec.nominal_scenario(law, duration)
        outcome = run_group(template, runs, duration, threads, keep=max(0, keep - start))
    table = {"index": np.arange(start, stop), "seed": [spec.run_seed(i) for i in indices]}
    table |= {"law": [law] * n, "status": outcome.status, **draws, **outcome.metrics}
    kept = [
        (start + j, {k: v[:, j] for k, v in outcome.series.items()}, outcome.coordinates[:, j])
        for j in range(outcome.coordinates.shape[1] if outcome.coordinates.ndim == 3 else 0)
    ]
    return pd.DataFrame(table), kept


def _chunks(spec: CampaignSpec, done: dict[str, set[int]]) -> Iterator[tuple[str, int, int]]:
    """The chunks with a run not yet done, drawn lazily (a huge campaign starts at once)."""
    for law in spec.laws:
        finished = done.get(law, set())
        for start in range(0, spec.samples, spec.chunk):
            stop = min(start + spec.chunk, spec.samples)
            if not finished or any(i not in finished for i in range(start, stop)):
                yield law, start, stop


def _identity(spec: CampaignSpec, duration: float) -> dict[str, Any]:
    """What makes two campaigns the same (the chunk size does not)."""
    document = json.loads(json.dumps(spec.source, default=str))
    document.get("campaign", {}).pop("chunk", None)
    return {
        "source": document, "samples": spec.samples, "plant": spec.plant,
        "laws": list(spec.laws), "duration": duration,
    }  # fmt: skip


def _kept_results(spec: CampaignSpec, law: str, kept: list, duration: float) -> list:
    """(index, SlewResult) of each kept series, with the metadata a replay reads."""
    results = []
    for index, series, coordinates in kept:
        scenario = spec.scenario(index, law, duration)
        metadata = {
            "plant": spec.plant, "law": law, "duration": duration, "campaign_index": index,
            "control_dt": spec.control_dt, "n_segments": spec.n_segments,
            "max_torque": spec.design.max_torque,
            "total_inertia": scenario.spacecraft.total_inertia,
            "spacecraft": scenario.spacecraft.to_dict(),
            "design_spacecraft": spec.design.to_dict(),
            "hardware": scenario.hardware.to_dict(),
            "controller_settings": spec.law_settings(law),
            "target": {"angle": 0.0, "rate": 0.0,
                       "acceleration": scenario.target_acceleration},
        }  # fmt: skip
        name = plant_entry(spec.plant).coordinate_name
        results.append((index, SlewResult(series, name, coordinates, metadata)))
    return results


def _stderr(line: str) -> None:
    sys.stderr.write(f"spaceslew campaign: {line}\n")


def check_campaign(spec: CampaignSpec, force: bool = False) -> tuple[float, float]:
    """(duration s, estimated wall time s) of ``spec``, after the single-run path's
    refusals on the nominal run of every law and the cost check (above
    :data:`~spaceslew.sim.cost.MAX_ESTIMATED_WALL_S` refused unless ``force``)."""
    duration = campaign_duration(spec)
    for law in spec.laws:
        nominal = spec.nominal_scenario(law, duration)
        check_before_build(nominal.with_(force=force))
        check_sampled_law(nominal)
    return duration, check_campaign_cost(spec, duration, force)


def run_campaign(
    spec: CampaignSpec, out: str | Path, scheduler: str | None = None,
    threads: int | None = None, keep: int = 0, progress: bool = True, *,
    force: bool = False, timeout: float = DEFAULT_TIMEOUT_S, verbose: bool = False,
    notice: Callable[[str], None] = _stderr,
) -> dict[str, Any]:  # fmt: skip
    """Run (or finish) ``spec`` into ``out``; return the campaign.json document.

    Everything is checked before the directory is touched: the scheduler's address, the
    single-run refusals, the estimated cost (:func:`check_campaign`). ``out`` (resolved)
    is then locked for the whole campaign (:func:`spaceslew.io.run_dir.output_lock`):
    a second campaign into the same directory is refused, naming this one's PID. Its
    files are kept by :class:`~spaceslew.studies.campaign_store.CampaignStore`.
    """
    if scheduler is not None:
        scheduler = check_address(scheduler)
        timeout = check_timeout(timeout)
    duration, _ = check_campaign(spec, force)
    if scheduler not in (None, "local"):
        probe(scheduler, timeout)  # before the directory is made: nothing to clean up
    with output_lock(out):
        store = CampaignStore(resolve_out(out), notice)
        run = _Run(spec, store, duration, keep, progress)
        return run.finish(scheduler, threads, timeout, verbose)


class _Run:
    """One session of a campaign: the chunks still to run, then the final outputs."""

    def __init__(
        self, spec: CampaignSpec, store: CampaignStore, duration: float, keep: int,
        progress: bool,
    ) -> None:  # fmt: skip
        self.spec, self.store, self.duration, self.keep = spec, store, duration, keep
        store.claim(_identity(spec, duration))
        self.done = store.done_runs(keep)
        self.progress, self.simulated = progress, 0

    def finish(
        self, scheduler: str | None, threads: int | None, timeout: float, verbose: bool
    ) -> dict[str, Any]:
        from tqdm import tqdm

        spec = self.spec
        total = spec.samples * len(spec.laws)
        already = sum(len({i for i in s if i < spec.samples}) for law, s in self.done.items()
                      if law in spec.laws)  # fmt: skip
        started = time.perf_counter()
        bar = tqdm(
            total=total, initial=already, unit="run", disable=not self.progress, desc="campaign"
        )
        with bar:
            for chunk, (rows, kept) in self._results(scheduler, threads, timeout, verbose):
                law, start, stop = chunk
                bar.set_description(f"campaign {law}")
                self.store.write_chunk(
                    law, start, stop, rows, _kept_results(spec, law, kept, self.duration)
                )
                self.simulated += stop - start
                bar.update(stop - start)
        return self._final(scheduler, threads, time.perf_counter() - started)

    def _results(
        self, scheduler: str | None, threads: int | None, timeout: float, verbose: bool
    ) -> Iterator[tuple[tuple[str, int, int], Any]]:
        spec, duration, keep = self.spec, self.duration, self.keep
        todo = _chunks(spec, self.done)
        if scheduler is None:
            for chunk in todo:
                yield chunk, run_chunk(spec, *chunk, duration, threads, keep)
            return
        jobs = ((c, (spec, *c, duration, threads, keep)) for c in todo)
        yield from run_on_cluster(scheduler, jobs, run_chunk, timeout, verbose)

    def _final(self, scheduler: str | None, threads: int | None, wall: float) -> dict[str, Any]:
        spec, store = self.spec, self.store
        runs = _collect(store, spec)
        n_steps = control_steps(self.duration, spec.control_dt)
        store.place_file(RUNS_FILE, lambda p: runs.to_parquet(p, index=False))
        document = {
            "spec": json.loads(json.dumps(spec.source, default=str)),
            "samples": spec.samples, "laws": list(spec.laws), "plant": spec.plant,
            "duration": self.duration, "control_dt": spec.control_dt,
            "control_steps": n_steps, "seed": spec.seed,
            "chunk": spec.chunk, "scheduler": scheduler or "in-process", "threads": threads,
            "versions": package_versions(), "wall_time_s": wall,
            "runs_this_session": self.simulated,
            "sim_steps_per_s": self.simulated * n_steps / wall
            if self.simulated and wall > 0 else None,
            "ok_runs": int((runs["status"] == "ok").sum()),
            "metric_keys": list(METRIC_KEYS), "dispersed": list(spec.parameters),
        }  # fmt: skip
        text = json.dumps(document, indent=2, allow_nan=False)
        store.place_file(CAMPAIGN_FILE, lambda p: p.write_text(text, encoding="utf-8"))
        from spaceslew.studies.campaign_table import figure_context
        from spaceslew.viz.campaign_figures import write_campaign_figures

        context = figure_context(spec)
        store.place_directory(
            "figures/", lambda d: write_campaign_figures(runs, spec.parameters, d, **context)
        )
        return document


def _collect(store: CampaignStore, spec: CampaignSpec) -> pd.DataFrame:
    """Every listed chunk's rows, each (law, index) once, sorted; checked complete."""
    out = store.out
    parts = [_read_chunk(p) for p in store.chunk_paths()]
    runs = pd.concat(parts, ignore_index=True).drop_duplicates(["law", "index"])
    runs = runs[runs["law"].isin(spec.laws) & (runs["index"] < spec.samples)]
    order = {law: k for k, law in enumerate(spec.laws)}
    runs = runs.sort_values(["law", "index"], key=lambda c: c.map(order) if c.name == "law" else c)
    expected = spec.samples * len(spec.laws)
    if len(runs) != expected:
        raise ParameterError(f"campaign in {str(out)!r} has {len(runs)} of {expected} runs")
    return runs.reset_index(drop=True)


def _read_chunk(path: Path) -> pd.DataFrame:
    try:
        return pd.read_parquet(path)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        raise ParameterError(
            f"{str(path)!r} is corrupt although it matches manifest.json ({type(exc).__name__}):"
            " remove it and run the campaign again to re-run its chunk"
        ) from None
