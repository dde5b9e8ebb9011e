"""Many runs over the machine's cores: :func:`run_parallel`, and the picklable jobs
:func:`simulate` and :func:`simulate_metrics`.

A ``multiprocessing`` pool (a :class:`~spaceslew.sim.scenario.Scenario` is picklable),
with a progress bar (:mod:`spaceslew.io.progress`); compare, tune and robustness use it.
A job made of several steps (tune's Nelder-Mead: one run per evaluation) calls
:func:`tick` after each, so its bar moves while it runs.

The workers never outlive the run: any exception in the parent (a failed job) terminates
the pool at once; the workers ignore Ctrl-C (the CLI's handler in the parent reports it
and kills them), and on Linux each worker is also sent SIGTERM by the kernel if its
parent dies without cleaning up (``PR_SET_PDEATHSIG``: even a SIGKILLed parent leaves no
orphan).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import queue as queue_module
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from functools import partial
from typing import Any, TypeVar

from spaceslew.errors import ParameterError
from spaceslew.io.progress import progress_bar
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import run

__all__ = ["default_workers", "run_parallel", "simulate", "simulate_metrics", "tick"]

T = TypeVar("T")


X = TypeVar("X")

#: Ticks of one simulation job (:func:`simulate`): its bar moves by 1 % of a run.
RUN_TICKS = 100
#: s, how often the parent process collects the workers' ticks.
TICK_POLL_S = 0.25
#: prctl option: the signal a process receives when its parent thread exits (Linux).
_PR_SET_PDEATHSIG = 1

# Where tick() reports: (job index, steps) onto a queue in a worker process, a callable in
# the parent (workers=1); None outside run_parallel.
_ticks: Any = None
_job_index = 0


def default_workers(n_jobs: int) -> int:
    """Processes for ``n_jobs`` runs: one per core, at most one per job."""
    return max(1, min(os.cpu_count() or 1, n_jobs))


def tick(steps: int = 1) -> None:
    """Report ``steps`` more steps of the running job to its bar (a no-op elsewhere)."""
    if _ticks is not None:
        _ticks.put((_job_index, steps))


def _init_worker(parent_pid: int, ticks: Any) -> None:
    """In each worker: Ctrl-C is the parent's to report; SIGTERM/SIGHUP end the worker
    (not the CLI's handlers inherited through fork); the parent's death ends it too."""
    global _ticks
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before prctl took effect
            os._exit(1)
    _ticks = ticks
    if ticks is not None:
        ticks.cancel_join_thread()  # a worker exits without waiting for unread ticks


def _indexed_job(job: Callable[[X], T], indexed_item: tuple[int, X]) -> tuple[int, T]:
    global _job_index
    _job_index, item = indexed_item
    return _job_index, job(item)


class _Counter:
    """The bar's count: ``steps`` per job, ticks capped per job, the rest at its end."""

    def __init__(self, bar: Any, steps: int, jobs: int, unit: str) -> None:
        self.bar, self.steps, self.jobs, self.unit = bar, steps, jobs, unit
        self.seen: dict[int, int] = {}
        self.finished: set[int] = set()

    def put(self, report: tuple[int, int]) -> None:
        index, steps = report
        if index in self.finished:
            return
        done = self.seen.get(index, 0)
        add = max(0, min(steps, self.steps - done))
        self.seen[index] = done + add
        self.bar.update(add)

    def finish(self, index: int, note: str) -> None:
        self.put((index, self.steps))
        self.finished.add(index)
        last = f", last: {note}" if note else ""
        self.bar.set_postfix_str(f"{len(self.finished)}/{self.jobs} {self.unit}s done{last}")


def run_parallel(
    items: Sequence[X],
    job: Callable[[X], T],
    workers: int | None = None,
    label: str = "runs",
    progress: bool = True,
    note: Callable[[X], str] | None = None,
    steps_per_item: int | None = None,
    unit: str = "run",
) -> list[T]:
    """``[job(x) for x in items]``, in order, over ``workers`` processes.

    ``job`` must be a module-level function and the items picklable (a Scenario is).
    Items that are all Scenarios are costed first
    (:func:`spaceslew.sim.study_cost.check_study_cost`: refused above the wall-time limit
    unless every one has ``force``).
    ``workers=1`` runs in this process (no pool). A progress bar on stderr moves by the
    job's :func:`tick` calls, ``steps_per_item`` per job (default: :data:`RUN_TICKS` for
    :func:`simulate` and :func:`simulate_metrics`, which tick as their run goes, else 1),
    and counts the finished jobs (``unit``, with ``note(item)``, default a scenario's
    law, of the last one).
    """
    if not items:
        return []
    workers = default_workers(len(items)) if workers is None else workers
    if workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
    if all(isinstance(item, Scenario) for item in items):
        from spaceslew.sim.study_cost import check_study_cost

        check_study_cost(items, workers, label)  # type: ignore[arg-type]
    if steps_per_item is None:
        steps_per_item = RUN_TICKS if job in (simulate, simulate_metrics) else 1
    describe = note or (lambda item: str(getattr(item, "law", "")))
    bar_format = "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]"
    total = len(items) * steps_per_item
    with progress_bar(total, label, progress, bar_format=bar_format) as bar:
        counter = _Counter(bar, steps_per_item, len(items), unit)
        bar.set_postfix_str(f"0/{len(items)} {unit}s done", refresh=False)
        if workers == 1:
            return _in_process(items, job, counter, describe)
        return _in_pool(items, job, workers, counter, describe)


def _in_process(
    items: Sequence[X], job: Callable[[X], T], counter: _Counter, describe: Callable[[X], str]
) -> list[T]:
    global _ticks, _job_index
    results = []
    _ticks = counter
    try:
        for index, item in enumerate(items):
            _job_index = index
            results.append(job(item))
            counter.finish(index, describe(item))
    finally:
        _ticks = None
    return results


def _in_pool(
    items: Sequence[X],
    job: Callable[[X], T],
    workers: int,
    counter: _Counter,
    describe: Callable[[X], str],
) -> list[T]:
    context = multiprocessing.get_context()
    ticks = context.Queue() if counter.steps > 1 else None  # only a stepped job ticks
    results: list[Any] = [None] * len(items)
    pool = context.Pool(workers, initializer=_init_worker, initargs=(os.getpid(), ticks))
    try:
        finished = pool.imap_unordered(partial(_indexed_job, job), enumerate(items))
        for index, value in _polled(finished, ticks, counter):
            results[index] = value
            counter.finish(index, describe(items[index]))
    except BaseException:
        pool.terminate()  # running jobs stop now, not when they finish
        raise
    else:
        pool.close()
    finally:
        pool.join()
    return results


def _polled(finished: Any, ticks: Any, counter: _Counter) -> Iterator[tuple[int, Any]]:
    """The pool's results as they come, the workers' ticks drained every TICK_POLL_S."""
    while True:
        try:
            result = finished.next(timeout=TICK_POLL_S)
        except multiprocessing.TimeoutError:
            _drain(ticks, counter)
            continue
        except StopIteration:
            return
        _drain(ticks, counter)
        yield result


def _drain(ticks: Any, counter: _Counter) -> None:
    while ticks is not None:
        try:
            counter.put(ticks.get_nowait())
        except queue_module.Empty:
            return


class _RunTicks:
    """Turns a run's fraction done into :data:`RUN_TICKS` ticks of its job's bar."""

    def __init__(self) -> None:
        self.sent = 0

    def __call__(self, fraction: float) -> None:
        due = int(RUN_TICKS * fraction)
        if due > self.sent:
            tick(due - self.sent)
            self.sent = due


def simulate(scenario: Scenario) -> SlewResult:
    """One run (a picklable job for :func:`run_parallel`; it ticks its bar as it goes)."""
    return run(scenario, progress=_RunTicks())


def simulate_metrics(scenario: Scenario) -> dict[str, float | int | None]:
    """One run's metrics only (small to send back from a worker)."""
    return simulate(scenario).metrics()
