"""Many runs over the machine's cores: :func:`run_parallel`, and the picklable jobs
:func:`simulate` and :func:`simulate_metrics`.

A ``multiprocessing`` pool (a :class:`~spaceslew.sim.scenario.Scenario` is picklable),
with a progress bar; compare, tune and robustness use it. The workers never outlive the
run: any exception in the parent (a failed job, Ctrl-C, SIGTERM or SIGHUP turned into an
exception by the CLI) terminates the pool at once, the workers ignore Ctrl-C (the parent
alone reports it), and on Linux each worker is also sent SIGTERM by the kernel if its
parent dies without cleaning up (``PR_SET_PDEATHSIG``: even a SIGKILLed parent leaves no
orphan).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, TypeVar

from spaceslew.errors import ParameterError
from spaceslew.io.progress import ProgressBar
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import run

__all__ = ["default_workers", "run_parallel", "simulate", "simulate_metrics"]

T = TypeVar("T")
X = TypeVar("X")

#: prctl option: the signal a process receives when its parent thread exits (Linux).
_PR_SET_PDEATHSIG = 1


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
        pool = multiprocessing.get_context().Pool(
            workers, initializer=_worker_setup, initargs=(os.getpid(),)
        )
        try:
            for index, value in pool.imap_unordered(partial(_indexed, job), enumerate(items)):
                results[index] = value
                bar.advance(describe(items[index]))
        except BaseException:
            pool.terminate()  # running jobs stop now, not when they finish
            raise
        else:
            pool.close()
        finally:
            pool.join()
    return results


def _indexed(job: Callable[[X], T], indexed_item: tuple[int, X]) -> tuple[int, T]:
    index, item = indexed_item
    return index, job(item)


def _worker_setup(parent_pid: int) -> None:
    """In each worker: Ctrl-C is the parent's to report; SIGTERM/SIGHUP end the worker
    (not the CLI's handlers inherited through fork); the parent's death ends it too."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before prctl took effect
            os._exit(1)


def simulate(scenario: Scenario) -> SlewResult:
    """One run (a picklable job for :func:`run_parallel`)."""
    return run(scenario)


def simulate_metrics(scenario: Scenario) -> dict[str, float | int | None]:
    """One run's metrics only (small to send back from a worker)."""
    return simulate(scenario).metrics()
