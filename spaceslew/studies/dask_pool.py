"""Chunks on a Dask cluster, every fault one :class:`~spaceslew.errors.ClusterError`.

:func:`check_address` refuses a malformed address at once (``local``, or
``[tcp://|tls://]HOST:PORT`` with a port from 1 to 65535). :func:`run_on_cluster` then

* connects within ``timeout`` s: an unreachable address, or a server that is not a Dask
  scheduler (one that never answers, or answers something else), is named;
* waits at most ``timeout`` s for a first worker;
* keeps at most :data:`IN_FLIGHT_PER_WORKER` chunks per worker submitted (chunks are
  drawn lazily, so a huge campaign starts at once), and yields each finished chunk;
* fails, naming the address, once the cluster has had no worker for ``timeout`` s, or
  when the scheduler goes away. A worker lost among several is Dask's to retry: its
  chunk runs again elsewhere with the same inputs, so the same bits.

What was yielded before a failure has been written by the caller: a restart finishes
the rest. Dask's own logging is silenced unless ``verbose``.
"""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from spaceslew.errors import ClusterError, ParameterError

__all__ = [
    "DEFAULT_TIMEOUT_S",
    "MAX_TIMEOUT_S",
    "check_address",
    "check_timeout",
    "probe",
    "run_on_cluster",
]

#: s, how long a cluster may be unreachable, workerless or silent before the campaign fails.
DEFAULT_TIMEOUT_S = 30.0
#: s, the longest timeout that may be set.
MAX_TIMEOUT_S = 60.0
#: Chunks submitted per worker at a time (one running, one queued).
IN_FLIGHT_PER_WORKER = 2
#: s, how often the cluster is looked at while no chunk finishes.
POLL_S = 0.5
_ADDRESS = re.compile(r"^(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")
_LOGGERS = ("distributed", "tornado", "asyncio", "bokeh")


def check_address(address: str) -> str:
    """``address`` if it is ``local`` or a scheduler address; else ParameterError."""
    if address == "local":
        return address
    match = _ADDRESS.match(address)
    if match is None or not 1 <= int(match.group(3)) <= 65535:
        raise ParameterError(
            f"--scheduler {address!r}: expected 'local' or a scheduler address "
            "[tcp://]HOST:PORT with a port from 1 to 65535"
        )
    return address if match.group(1) else f"tcp://{address}"


def check_timeout(seconds: float) -> float:
    """``seconds`` if 0 < seconds <= :data:`MAX_TIMEOUT_S`."""
    if not 0.0 < seconds <= MAX_TIMEOUT_S:
        raise ParameterError(
            f"--scheduler-timeout must be > 0 and <= {MAX_TIMEOUT_S:g} s, got {seconds!r}"
        )
    return seconds


@contextmanager
def _quiet(verbose: bool) -> Iterator[None]:
    """Dask's loggers (configured when distributed is imported) and warnings silenced."""
    import warnings

    import distributed  # noqa: F401 - its import sets its loggers' levels: set them after

    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in _LOGGERS]
    loggers = [logging.getLogger(n) for n in (*_LOGGERS, *names)]
    levels = [(logger, logger.level) for logger in loggers]
    with warnings.catch_warnings():
        if not verbose:
            warnings.simplefilter("ignore")
            for logger in loggers:
                logger.setLevel(logging.CRITICAL + 1)
        try:
            yield
        finally:
            for logger, level in levels:
                logger.setLevel(level)


def _connect(address: str, timeout: float, verbose: bool) -> tuple[Any, Any]:
    from dask.distributed import Client, LocalCluster

    if address == "local":
        silence = logging.INFO if verbose else logging.CRITICAL + 1
        cluster = LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
            silence_logs=silence,
        )  # fmt: skip
        return Client(cluster, set_as_default=False), cluster
    probe(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - it answered the probe, then failed
        raise _gone(address, exc) from None
    return client, None


def probe(address: str, timeout: float) -> None:
    """Ask ``address`` who it is, within ``timeout`` s: a Dask scheduler says so. A
    server that never answers, or answers something else (its bytes read as a frame
    length can ask for exabytes), is refused here rather than hanging the Client."""
    import asyncio

    from distributed.comm import connect

    async def identity() -> Any:
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        answer = asyncio.run(asyncio.wait_for(identity(), timeout))
    except TimeoutError:
        raise ClusterError(
            f"--scheduler {address}: no Dask scheduler answered within {timeout:g} s "
            "(nothing listening, or a server that is not a Dask scheduler)"
        ) from None
    except (Exception, MemoryError) as exc:  # noqa: BLE001 - whatever it sent
        detail = f": {str(exc)[:120]}" if isinstance(exc, OSError) else ""
        raise ClusterError(
            f"--scheduler {address}: not a Dask scheduler, or unreachable "
            f"({type(exc).__name__}{detail})"
        ) from None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise ClusterError(f"--scheduler {address}: the server there is not a Dask scheduler")


def _workers(client: Any, address: str) -> int:
    try:
        return len(client.scheduler_info(n_workers=-1)["workers"])
    except Exception as exc:  # noqa: BLE001 - any failure to talk to it is the same fault
        raise _gone(address, exc) from None


def _gone(address: str, exc: BaseException) -> ClusterError:
    return ClusterError(
        f"--scheduler {address}: the Dask scheduler went away ({type(exc).__name__}); the "
        "chunks already written are kept: run the campaign again to finish it"
    )


def run_on_cluster(
    address: str, jobs: Iterable[tuple[Any, tuple]], job: Callable[..., Any],
    timeout: float = DEFAULT_TIMEOUT_S, verbose: bool = False,
) -> Iterator[tuple[Any, Any]]:  # fmt: skip
    """``(key, job(*args))`` for every ``(key, args)`` of ``jobs``, as they finish, on
    the cluster at ``address`` (module docstring)."""
    with _quiet(verbose):
        client, cluster = _connect(address, timeout, verbose)
        try:
            yield from _run(client, address, iter(jobs), job, timeout)
        finally:
            _close(client, cluster)


def _close(client: Any, cluster: Any) -> None:
    try:
        client.close(timeout=5)
        if cluster is not None:
            cluster.close(timeout=5)
    except Exception:  # noqa: BLE001, S110 - closing a dead cluster: nothing left to do
        pass


def _run(
    client: Any, address: str, jobs: Iterator[tuple[Any, tuple]], job: Callable[..., Any],
    timeout: float,
) -> Iterator[tuple[Any, Any]]:  # fmt: skip
    _wait_for_workers(client, address, timeout)
    running: dict[Any, Any] = {}
    exhausted, idle_since = False, None
    while True:
        room = IN_FLIGHT_PER_WORKER * max(1, _workers(client, address))
        while not exhausted and len(running) < room:
            item = next(jobs, None)
            if item is None:
                exhausted = True
                break
            key, args = item
            running[client.submit(job, *args, pure=False)] = key
        if not running:
            return
        done = [future for future in running if future.done()]
        if not done:
            time.sleep(POLL_S)
        for future in done:
            yield running.pop(future), _result(future, address)
        idle_since = _watch(client, address, timeout, idle_since, bool(done))


def _result(future: Any, address: str) -> Any:
    from dask.distributed import CancelledError

    try:
        return future.result()
    except CancelledError as exc:
        raise _gone(address, exc) from None
    except Exception as exc:
        if type(exc).__name__ == "KilledWorker":
            raise ClusterError(
                f"--scheduler {address}: a chunk killed every worker that ran it "
                f"({exc}); the chunks already written are kept"
            ) from None
        raise


def _watch(
    client: Any, address: str, timeout: float, since: float | None, moved: bool
) -> float | None:
    """When the cluster has had no worker since: fail after ``timeout`` s of it."""
    if moved or _workers(client, address) > 0:
        return None
    now = time.monotonic()
    if since is None:
        return now
    if now - since > timeout:
        raise ClusterError(
            f"--scheduler {address}: the cluster lost every worker and none came back "
            f"within {timeout:g} s; the chunks already written are kept: run again to finish"
        )
    return since


def _wait_for_workers(client: Any, address: str, timeout: float) -> None:
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ClusterError(
            f"--scheduler {address}: the Dask scheduler has no worker (waited {timeout:g} s)"
        ) from None
    except Exception as exc:  # noqa: BLE001
        raise _gone(address, exc) from None
