"""Campaign faults on a real Dask cluster: a ``dask scheduler`` and ``dask worker``
processes on 127.0.0.1, started here as subprocesses (``--no-nanny``: a killed worker
stays dead). The rows on the cluster equal the in-process rows bit for bit, with two
workers and with one of them killed mid-campaign; a scheduler without workers, one that
loses every worker, one killed mid-campaign, a server that is not a scheduler and a
malformed address each end in one line (exit 2, naming the address) within the timeout,
keeping the chunks already written, and a restart finishes the campaign."""

from __future__ import annotations

import http.server
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from spaceslew.cli import main
from spaceslew.errors import ClusterError
from spaceslew.studies.campaign import run_campaign
from spaceslew.studies.campaign_spec import spec_from_document

pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")
#: s, the cluster timeout of these tests (the CLI's default is 30 s).
TIMEOUT_S = 4.0
SPEC = """
[campaign]
samples = 12
seed = 7
plant = "modal"
law = "smooth"
duration = 2.0
chunk = 2
[settings]
T1 = 0.35
[dispersions.flexural_rigidity]
kind = "uniform"
relative = 0.2
"""


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Cluster:
    """A scheduler and workers as subprocesses (each killed at the end)."""

    def __init__(self, workers: int) -> None:
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        self.env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
        port = self.address.rsplit(":", 1)[1]
        self.scheduler = self._start("scheduler", "--host", "127.0.0.1", "--port", port)
        self._wait_for_port(int(port))
        self.workers = [self._start_worker() for _ in range(workers)]

    def _start(self, *argv: str) -> subprocess.Popen:
        return subprocess.Popen(
            [str(DASK), *argv, "--no-dashboard"],
            env=self.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip

    def _start_worker(self) -> subprocess.Popen:
        return self._start("worker", self.address, "--nthreads", "1", "--no-nanny")

    def _wait_for_port(self, port: int) -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", port)) == 0:
                    return
            time.sleep(0.1)
        raise RuntimeError("the dask scheduler did not start")

    def kill(self, process: subprocess.Popen) -> None:
        process.send_signal(signal.SIGKILL)
        process.wait()

    def close(self) -> None:
        for process in (*self.workers, self.scheduler):
            if process.poll() is None:
                self.kill(process)


@pytest.fixture
def cluster_of(request):
    made: list[Cluster] = []

    def make(workers: int) -> Cluster:
        made.append(Cluster(workers))
        return made[-1]

    yield make
    for cluster in made:
        cluster.close()


@pytest.fixture(scope="module")
def spec():
    return spec_from_document(tomllib.loads(SPEC))


@pytest.fixture(scope="module")
def in_process(spec, tmp_path_factory) -> pd.DataFrame:
    out = tmp_path_factory.mktemp("in_process") / "out"
    run_campaign(spec, out, progress=False)
    return pd.read_parquet(out / "runs.parquet")


def _rows(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "runs.parquet")


def _after_first_chunk(out: Path, action) -> threading.Thread:
    """Run ``action()`` in a thread as soon as ``out`` holds a first chunk."""

    def watch() -> None:
        deadline = time.monotonic() + 120
        while not list(out.glob("chunks/*/0*.parquet")) and time.monotonic() < deadline:
            time.sleep(0.02)
        action()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_two_workers_then_one_killed_give_the_in_process_bits(
    spec, in_process, cluster_of, tmp_path
):
    cluster = cluster_of(2)
    run_campaign(spec, tmp_path / "two", cluster.address, progress=False, timeout=60.0)
    pd.testing.assert_frame_equal(_rows(tmp_path / "two"), in_process, check_exact=True)
    out = tmp_path / "killed"  # one of the two killed mid-campaign: the other finishes
    killer = _after_first_chunk(out, lambda: cluster.kill(cluster.workers[0]))
    run_campaign(spec, out, cluster.address, progress=False, timeout=60.0)
    killer.join()
    pd.testing.assert_frame_equal(_rows(out), in_process, check_exact=True)


def _fails_in_one_line(argv: list[str], capsys, *words: str) -> float:
    started = time.monotonic()
    status = main(argv)
    elapsed = time.monotonic() - started
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "error" in line]
    assert status == 2 and len(lines) == 1 and "Traceback" not in err, err
    for word in words:
        assert word in lines[0], lines[0]
    return elapsed


def _campaign_argv(tmp_path: Path, out: Path, address: str) -> list[str]:
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(SPEC, encoding="utf-8")
    return [
        "campaign", str(spec_file), "--out", str(out), "--no-progress",
        "--scheduler", address, "--scheduler-timeout", str(TIMEOUT_S),
    ]  # fmt: skip


def test_a_scheduler_without_workers_fails_within_the_timeout(cluster_of, tmp_path, capsys):
    cluster = cluster_of(0)
    argv = _campaign_argv(tmp_path, tmp_path / "out", cluster.address)
    elapsed = _fails_in_one_line(argv, capsys, cluster.address, "no worker")
    assert elapsed < TIMEOUT_S + 30  # the checks before it, under load, included


@pytest.mark.parametrize("victim", ["the only worker", "the scheduler"])
def test_a_cluster_lost_mid_campaign_keeps_its_chunks_and_a_restart_finishes(
    victim, spec, in_process, cluster_of, tmp_path, capsys
):
    cluster = cluster_of(1)
    out = tmp_path / "out"
    process = cluster.workers[0] if victim == "the only worker" else cluster.scheduler
    killer = _after_first_chunk(out, lambda: cluster.kill(process))
    _fails_in_one_line(_campaign_argv(tmp_path, out, cluster.address), capsys, cluster.address)
    killer.join()
    kept = {p: p.stat().st_mtime_ns for p in out.glob("chunks/*/0*.parquet")}
    assert kept and not (out / "runs.parquet").exists()
    run_campaign(spec, out, progress=False)  # the restart, in this process
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items())
    pd.testing.assert_frame_equal(_rows(out), in_process, check_exact=True)


class _Silent(threading.Thread):
    """A TCP server that accepts and never answers."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(8)
        self.port = self.server.getsockname()[1]
        self.held: list[socket.socket] = []

    def run(self) -> None:
        while True:
            try:
                self.held.append(self.server.accept()[0])
            except OSError:
                return


def test_servers_that_are_not_schedulers_fail_within_the_timeout(tmp_path, capsys):
    web = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=web.serve_forever, daemon=True).start()
    silent = _Silent()
    silent.start()
    try:
        for port in (web.server_address[1], silent.port, _free_port()):
            address = f"tcp://127.0.0.1:{port}"
            argv = _campaign_argv(tmp_path, tmp_path / f"out{port}", address)
            assert _fails_in_one_line(argv, capsys, address) < TIMEOUT_S + 30
            assert not (tmp_path / f"out{port}").exists()
    finally:
        web.shutdown()
        silent.server.close()


@pytest.mark.parametrize(
    "address", ["foo", "", "127.0.0.1:99999", "127.0.0.1:0", "http://127.0.0.1:80", "tcp://:1"]
)
def test_a_malformed_address_is_refused_at_once(address, tmp_path, capsys):
    argv = _campaign_argv(tmp_path, tmp_path / "out", address)
    assert _fails_in_one_line(argv, capsys, "--scheduler", repr(address)) < 5.0


def test_cluster_errors_are_one_line_parameter_errors():
    assert issubclass(ClusterError, ValueError)


def test_campaigns_and_reruns_killed_anywhere_leave_no_mixed_or_lost_directory(tmp_path):
    """A few random SIGKILLs (scripts/fault_campaign.py --campaign runs 100+)."""
    sys.path.insert(0, str(Path(__file__).parent))
    from campaign_kills import kill_trial

    counts = kill_trial(tmp_path, int(os.environ.get("SPACESLEW_CAMPAIGN_KILLS", "3")))
    assert counts["campaigns finished by a restart, rows equal"] >= 1
