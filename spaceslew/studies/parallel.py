"""Many runs over the machine's cores: :func:`run_parallel`, and the picklable jobs
:func:`simulate` and :func:`simulate_metrics`.

``concurrent.futures.ProcessPoolExecutor`` (a :class:`~spaceslew.sim.scenario.Scenario`
is picklable), with a progress bar; compare, tune and robustness use it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from spaceslew.errors import ParameterError
from spaceslew.io.progress import ProgressBar
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import run

__all__ = ["default_workers", "run_parallel", "simulate", "simulate_metrics"]

T = TypeVar("T")


X = TypeVar("X")


def default_workers(n_jobs: int) -> int:
    """Processes for ``n_jobs`` runs: one per core, at most one per job."""
    return max(1, min(os.cpu_count() or 1, n_jobs))


def run_parallel(
    items: Sequence[X],
    job: Callable[[X], T],
    workers: int | None = None,
    label: str = "runs",
    progress: bool = True,
    note: Callable[[X], str] | None = None,
) -> list[T]:
    """``[job(x) for x in items]``, in order, over ``workers`` processes.

    ``job`` must be a module-level function and the items picklable (a Scenario is).
    ``workers=1`` runs in this process (no pool). A progress bar on stderr counts the
    finished jobs; ``note(item)`` (default: a scenario's law) is shown with each.
    """
    if not items:
        return []
    workers = default_workers(len(items)) if workers is None else workers
    if workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
    describe = note or (lambda item: str(getattr(item, "law", "")))
    results: list[Any] = [None] * len(items)
    with ProgressBar(len(items), label, enabled=progress) as bar:
        if workers == 1:
            for index, item in enumerate(items):
                results[index] = job(item)
                bar.advance(describe(item))
            return results
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(job, item): i for i, item in enumerate(items)}
            for future in as_completed(futures):
                index = futures[future]
                results[index] = future.result()
                bar.advance(describe(items[index]))
    return results


def simulate(scenario: Scenario) -> SlewResult:
    """One run (a picklable job for :func:`run_parallel`)."""
    return run(scenario)


def simulate_metrics(scenario: Scenario) -> dict[str, float | int | None]:
    """One run's metrics only (small to send back from a worker)."""
    return simulate(scenario).metrics()
