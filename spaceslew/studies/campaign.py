"""Run a campaign in chunks: ``runs.parquet``, ``campaign.json``, figures; restartable.

The runs of each law are cut into chunks of ``spec.chunk`` consecutive indices; a chunk
is one batch (:func:`run_chunk`: one batch plant, one batch controller, the batch closed
loop of :mod:`spaceslew.sim.batch_loop`) and its rows are written at once to
``DIR/chunks/<law>/<start>-<stop>.parquet`` (atomically). Restarting with the same
``DIR`` runs only the chunks whose rows are missing; the final ``runs.parquet`` holds
each (law, index) once. Every run's numbers are element-wise in its batch, so the rows
do not depend on the chunk size, the thread count or where a chunk ran.

Chunks run in this process (``scheduler=None``), on a Dask ``LocalCluster``
(``"local"``), or on an existing Dask distributed cluster (its scheduler address).
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.control.rigid import arc_times
from spaceslew.control.user_law import law_directory, law_of_directory
from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.io.run_dir import output_lock
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_loop import METRIC_KEYS, run_batch
from spaceslew.sim.loop import control_steps, package_versions
from spaceslew.sim.results import SlewResult, save_result
from spaceslew.sim.scenario import DURATION_FACTOR, DURATION_MARGIN_S
from spaceslew.sim.simulate import check_before_build, check_sampled_law
from spaceslew.studies.batched import batch_plant
from spaceslew.studies.campaign_spec import CampaignSpec

__all__ = ["CAMPAIGN_FILE", "RUNS_FILE", "campaign_duration", "run_campaign", "run_chunk"]

RUNS_FILE = "runs.parquet"
CAMPAIGN_FILE = "campaign.json"
SPEC_FILE = "spec.json"


def campaign_duration(spec: CampaignSpec) -> float:
    """s, the common run length: ``spec.duration``, else the longest run's default
    (DURATION_FACTOR * t_rigid + DURATION_MARGIN_S on the design's I and u0)."""
    if spec.duration is not None:
        return spec.duration
    state = ("initial_error", "initial_error_rate")
    runs = range(spec.samples) if set(spec.parameters) & set(state) else range(1)
    draws = [spec.draw(i) for i in runs]
    errors, rates = (np.array([d.get(k, spec.initial[k]) for d in draws]) for k in state)
    design = spec.design
    t_rigid = arc_times(errors, rates, design.total_inertia, design.max_torque, 0.0)[2]
    return float(DURATION_FACTOR * np.max(t_rigid) + DURATION_MARGIN_S)


def _plant(
    spec: CampaignSpec, law: str, crafts: list, hardware: list, draws: dict,
    threads: int | None, basis: Any, duration: float,
) -> Any:  # fmt: skip
    n = len(crafts)
    e0 = draws.get("initial_error", np.full(n, spec.initial["initial_error"]))
    rate0 = draws.get("initial_error_rate", np.full(n, spec.initial["initial_error_rate"]))
    template = spec.nominal_scenario(law, duration)
    steps = control_steps(duration, spec.control_dt)
    return batch_plant(template, crafts, hardware, e0, rate0, threads, basis, steps)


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
        hardware = [spec.hardware_of(i, v) for i, v in zip(indices, values, strict=True)]
        n = len(crafts)
        controller = build_batch_controller(
            law, [spec.design] * n, [spec.law_settings(law)] * n, spec.control_dt,
            [h.sensors for h in hardware],
        )  # fmt: skip
        basis = build_modal_model(spec.design) if controller.needs_modal_state else None
        plant = _plant(spec, law, crafts, hardware, draws, threads, basis, duration)
        accel = draws.get("target_acceleration", spec.initial["target_acceleration"])
        inertia = np.array([c.total_inertia for c in crafts])
        outcome = run_batch(
            plant, controller, Target(acceleration=accel), duration,
            spec.design.max_torque, inertia, keep=max(0, keep - start), basis=basis,
        )  # fmt: skip
    table = {"index": np.arange(start, stop), "seed": [spec.run_seed(i) for i in indices]}
    table |= {"law": [law] * n, "status": outcome.status, **draws, **outcome.metrics}
    kept = [
        (start + j, {k: v[:, j] for k, v in outcome.series.items()}, outcome.coordinates[:, j])
        for j in range(outcome.coordinates.shape[1] if outcome.coordinates.ndim == 3 else 0)
    ]
    return pd.DataFrame(table), kept


def _chunks(spec: CampaignSpec) -> Iterator[tuple[str, int, int]]:
    for law in spec.laws:
        for start in range(0, spec.samples, spec.chunk):
            yield law, start, min(start + spec.chunk, spec.samples)


def _chunk_file(out: Path, law: str, start: int, stop: int) -> Path:
    return out / "chunks" / law_directory(law) / f"{start:09d}-{stop:09d}.parquet"


def _chunk_files(out: Path) -> list[Path]:
    """The finished chunk files (a killed write leaves only a hidden temporary file)."""
    return [p for p in sorted((out / "chunks").glob("*/*.parquet")) if not p.name.startswith(".")]


def _done(out: Path) -> set[tuple[str, int]]:
    """(law, index) of every run already written in ``out``'s chunk files."""
    done: set[tuple[str, int]] = set()
    for path in _chunk_files(out):
        start, stop = (int(x) for x in path.stem.split("-"))
        done.update((law_of_directory(path.parent.name), i) for i in range(start, stop))
    return done


def _identity(spec: CampaignSpec, duration: float) -> dict[str, Any]:
    """What makes two campaigns the same (the chunk size does not)."""
    document = json.loads(json.dumps(spec.source, default=str))
    document.get("campaign", {}).pop("chunk", None)
    return {
        "source": document, "samples": spec.samples, "plant": spec.plant,
        "laws": list(spec.laws), "duration": duration,
    }  # fmt: skip


def _claim(out: Path, identity: dict[str, Any]) -> None:
    path = out / SPEC_FILE
    if path.exists():
        if json.loads(path.read_text(encoding="utf-8")) != identity:
            raise ParameterError(
                f"{str(out)!r} holds a different campaign ({SPEC_FILE} differs): use "
                "another --out, or the same spec and overrides to finish it"
            )
        return
    with staged_file(path) as staged:
        staged.write_text(json.dumps(identity, indent=2), encoding="utf-8")


def _executor(scheduler: str | None) -> Any:
    """A context manager giving ``submit(fn, *args) -> future`` and ``as_completed``."""
    if scheduler is None:
        return None
    from dask.distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True)
        return Client(cluster), cluster
    return Client(scheduler), None


def _save_kept(out: Path, spec: CampaignSpec, law: str, kept: list, duration: float) -> None:
    for index, series, coordinates in kept:
        metadata = {
            "plant": spec.plant, "law": law, "duration": duration, "campaign_index": index,
            "control_dt": spec.control_dt, "n_segments": spec.n_segments,
            "max_torque": spec.design.max_torque,
            "total_inertia": spec.scenario(index, law, duration).spacecraft.total_inertia,
        }  # fmt: skip
        name = "eta" if spec.plant == "modal" else "qpos"
        result = SlewResult(series, name, coordinates, metadata)
        save_result(result, out / "series" / law_directory(law) / f"run_{index:09d}")


def run_campaign(
    spec: CampaignSpec, out: str | Path, scheduler: str | None = None,
    threads: int | None = None, keep: int = 0, progress: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """Run (or finish) ``spec`` into ``out``; return the campaign.json document.

    ``out`` is locked for the whole campaign (:func:`spaceslew.io.run_dir.output_lock`):
    a second campaign into the same directory is refused, naming this one's PID.
    """
    with output_lock(out):
        return _run_campaign(spec, Path(out), scheduler, threads, keep, progress)


def _run_campaign(
    spec: CampaignSpec, out: Path, scheduler: str | None, threads: int | None, keep: int,
    progress: bool,
) -> dict[str, Any]:  # fmt: skip
    from tqdm import tqdm

    duration = campaign_duration(spec)
    for law in spec.laws:  # the single-run path's refusals, on the nominal run
        nominal = spec.nominal_scenario(law, duration)
        check_before_build(nominal)
        check_sampled_law(nominal)
    n_steps = control_steps(duration, spec.control_dt)
    _claim(out, _identity(spec, duration))
    done = _done(out)
    todo = [c for c in _chunks(spec) if any((c[0], i) not in done for i in range(c[1], c[2]))]
    started = time.perf_counter()
    total = spec.samples * len(spec.laws)
    finished = total - sum(stop - start for _, start, stop in todo)  # kept from before
    bar = tqdm(total=total, initial=finished, unit="run", disable=not progress, desc="campaign")

    def finish(chunk: tuple[str, int, int], rows: pd.DataFrame, kept: list) -> None:
        with staged_file(_chunk_file(out, *chunk)) as staged:
            rows.to_parquet(staged, index=False)
        _save_kept(out, spec, chunk[0], kept, duration)
        bar.update(chunk[2] - chunk[1])

    pool = _executor(scheduler)
    try:
        if pool is None:
            for chunk in todo:
                bar.set_description(f"campaign {chunk[0]}")
                finish(chunk, *run_chunk(spec, *chunk, duration, threads, keep))
        else:
            from dask.distributed import as_completed

            client = pool[0]
            futures = {
                client.submit(run_chunk, spec, *c, duration, threads, keep, pure=False): c
                for c in todo
            }
            for future in as_completed(futures):
                bar.set_description(f"campaign {futures[future][0]}")
                finish(futures[future], *future.result())
    finally:
        bar.close()
        if pool is not None:
            pool[0].close()
            if pool[1] is not None:
                pool[1].close()
    wall = time.perf_counter() - started
    runs = _collect(out, spec)
    with staged_file(out / RUNS_FILE) as staged:
        runs.to_parquet(staged, index=False)
    simulated = sum(stop - start for _, start, stop in todo)
    document = {
        "spec": json.loads(json.dumps(spec.source, default=str)),
        "samples": spec.samples, "laws": list(spec.laws), "plant": spec.plant,
        "duration": duration, "control_dt": spec.control_dt, "control_steps": n_steps,
        "chunk": spec.chunk, "scheduler": scheduler or "in-process", "threads": threads,
        "versions": package_versions(), "wall_time_s": wall,
        "runs_this_session": simulated,
        "sim_steps_per_s": simulated * n_steps / wall if simulated and wall > 0 else None,
        "ok_runs": int((runs["status"] == "ok").sum()),
        "metric_keys": list(METRIC_KEYS), "dispersed": list(spec.parameters),
    }  # fmt: skip
    with staged_file(out / CAMPAIGN_FILE) as staged:
        staged.write_text(json.dumps(document, indent=2, allow_nan=False), encoding="utf-8")
    from spaceslew.studies.campaign_table import figure_context
    from spaceslew.viz.campaign_figures import write_campaign_figures

    write_campaign_figures(runs, spec.parameters, out / "figures", **figure_context(spec))
    return document


def _collect(out: Path, spec: CampaignSpec) -> pd.DataFrame:
    """Every chunk's rows, each (law, index) once, sorted; checked complete."""
    parts = [pd.read_parquet(p) for p in _chunk_files(out)]
    runs = pd.concat(parts, ignore_index=True).drop_duplicates(["law", "index"])
    runs = runs[runs["law"].isin(spec.laws) & (runs["index"] < spec.samples)]
    order = {law: k for k, law in enumerate(spec.laws)}
    runs = runs.sort_values(["law", "index"], key=lambda c: c.map(order) if c.name == "law" else c)
    expected = spec.samples * len(spec.laws)
    if len(runs) != expected:
        raise ParameterError(f"campaign in {str(out)!r} has {len(runs)} of {expected} runs")
    return runs.reset_index(drop=True)
