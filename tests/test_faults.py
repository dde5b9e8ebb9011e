"""Fault injection: every hostile input and fault of issue 14 ends in one line and an exit
status (2 bad input, 1 failed simulation, 130 Ctrl-C, 128+n a stop signal), never a
traceback, a hang, a mixed output directory, a stray temporary or an orphan process.

The kill campaign runs ``SPACESLEW_FAULT_KILLS`` random kill points (default 6 here;
``scripts/fault_campaign.py`` runs 200+).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from spaceslew.cli import main
from spaceslew.cli.slew import RUN_FILES
from spaceslew.io.run_dir import (
    MANIFEST_FILE,
    OutputBusyError,
    lock_path,
    run_directory,
    stray_temporaries,
)
from spaceslew.sim.cost import MAX_PHYSICS_STEPS, RunCost, check_cost, plant_cost
from spaceslew.sim.results import RESULT_FILE, SUMMARY_FILE, load_result
from spaceslew.viz.recording import REPLAY_FILE

ROOT = Path(__file__).resolve().parents[1]
WRITER = Path(__file__).with_name("fault_writer.py")
KILL_POINTS = int(os.environ.get("SPACESLEW_FAULT_KILLS", "6"))


def spaceslew(*argv: str, timeout: float = 120.0, **popen: object) -> subprocess.CompletedProcess:
    """The CLI in a fresh process (as a user runs it)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "spaceslew", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        **popen,
    )


def assert_one_line_refusal(done: subprocess.CompletedProcess, status: int, *words: str) -> None:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == status, done.stderr
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    for word in words:
        assert word in lines[0], lines[0]


def spacecraft_file(tmp_path: Path, **values: float) -> str:
    path = tmp_path / "spacecraft.toml"
    body = "\n".join(f"{key} = {value!r}" for key, value in values.items())
    path.write_text(f"[spacecraft]\n{body}\n", encoding="utf-8")
    return str(path)


# --- inputs: crashes, hangs and silent nonsense of the issue, each refused in one line -------


@pytest.mark.parametrize(
    ("values", "words"),
    [
        ({"flexural_rigidity": 1e300}, ["flexural_rigidity", "1e+300"]),
        ({"linear_density": 1e300}, ["linear_density", "1e+300"]),
        ({"n_appendages": 1000}, ["n_appendages", "1000"]),
        # 1e6 (once 98 s per 3 s run) now runs in an estimated ~3 min at N = 14, under the
        # limit, with a progress bar; 1e8 needs ~20 M physics steps:
        ({"flexural_rigidity": 1e8}, ["physics steps", "--force"]),
        ({"flexural_rigidity": 1e9}, ["physics steps", "--force"]),  # was: runs for ever
    ],
)
def test_extreme_spacecraft_is_refused_before_any_step(tmp_path, capsys, values, words):
    status = main(["slew", "--spacecraft", spacecraft_file(tmp_path, **values)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert all(word in err for word in words), err


def test_validate_refuses_what_slew_refuses(tmp_path, capsys):
    status = main(["validate", "--spacecraft", spacecraft_file(tmp_path, flexural_rigidity=1e300)])
    assert status == 2 and "flexural_rigidity" in capsys.readouterr().err


def test_the_finest_chain_is_refused_with_its_estimated_cost(capsys):
    assert main(["slew", "--n-segments", "200"]) == 2  # ~4 h of wall time
    err = capsys.readouterr().err
    assert "estimated" in err and "h of wall time" in err and "--force" in err


def test_the_physics_step_cap_counts_integrator_steps_not_control_steps():
    class Stiff:  # a plant whose timestep is 1e-6 of its control period
        name, control_dt, timestep, n_dof = "mujoco", 1e-3, 1e-9, 22

    cost = plant_cost(Stiff(), 2_000)  # 2 s simulated
    assert cost.physics_steps == 2_000_000_000 > MAX_PHYSICS_STEPS
    with pytest.raises(ValueError, match="physics steps"):
        check_cost(cost, max_wall_s=math.inf)  # --force does not lift the cap
    cheap = RunCost(10, 1e-3, 1e-3, physics_steps=10, wall_s=1.0)
    assert check_cost(cheap) is cheap


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["slew", "--plant", "modal", "--tanh-unit", "deg"], ["max_stable_step()", "6.01e-05"]),
        (["slew", "--plant", "modal", "--control-dt", "10"], ["control_dt", "t_rigid"]),
        (
            ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--omega-n", "1e6"],
            ["omega_n", "clamped-appendage frequency"],
        ),
        (
            ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--offset", "2"],
            ["offset", "travel"],
        ),
        (["r2p2", "--scenario", "flexible-only", "--offset", "1e9"], ["offset", "1e+09"]),
        (
            ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--tanh-unit", "deg"],
            ["max_stable_step()"],
        ),
    ],
)
def test_runs_that_would_be_nonsense_are_refused(capsys, argv, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and all(word in err for word in words), err


def test_allow_unstable_runs_the_chattering_law_and_says_so(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["slew", "--plant", "modal", "--tanh-unit", "deg", "--out", str(out), "--json"]
    assert main([*argv, "--allow-unstable"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["torque_sign_changes"] > 1000  # the chatter it was refused for (4,480)
    assert load_result(out).metadata["allow_unstable"] is True


# --- result files ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "run"
    assert main(["slew", "--plant", "modal", "--duration", "2", "--out", str(out)]) == 0
    return out


def test_a_truncated_result_is_refused(saved_run, tmp_path, capsys):
    npz = tmp_path / "truncated.npz"
    data = (saved_run / RESULT_FILE).read_bytes()
    npz.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(npz)]) == 2
    assert "cannot read result" in capsys.readouterr().err


def test_a_result_that_no_longer_matches_its_manifest_is_refused(saved_run, tmp_path, capsys):
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in (RESULT_FILE, SUMMARY_FILE, MANIFEST_FILE):
        (copy / name).write_bytes((saved_run / name).read_bytes())
    with (copy / RESULT_FILE).open("ab") as handle:
        handle.write(b"\0")
    assert main(["replay", str(copy)]) == 2
    assert MANIFEST_FILE in capsys.readouterr().err


def test_a_result_full_of_nan_is_refused(saved_run, tmp_path, capsys):
    with np.load(saved_run / RESULT_FILE) as data:
        arrays = {key: data[key] for key in data.files}
    arrays["hub_angle"] = np.full_like(arrays["hub_angle"], np.nan)
    npz = tmp_path / "nan.npz"
    np.savez(npz, **arrays)
    assert main(["replay", str(npz)]) == 2
    err = capsys.readouterr().err
    assert "hub_angle" in err and "non-finite" in err
    assert not (tmp_path / REPLAY_FILE).exists()


def test_a_file_that_is_not_a_result_is_refused(tmp_path, capsys):
    readme = ROOT / "README.md"
    assert main(["replay", str(readme), "-o", str(tmp_path / "r.rrd")]) == 2
    err = capsys.readouterr().err
    assert "not an .npz archive" in err and "pickle" not in err


def test_an_absurd_exaggeration_is_refused(saved_run, tmp_path, capsys):
    argv = ["replay", str(saved_run), "-o", str(tmp_path / "r.rrd"), "--exaggeration", "1e300"]
    assert main(argv) == 2 and "exaggeration" in capsys.readouterr().err
    assert not (tmp_path / "r.rrd").exists()


# --- output directories ---------------------------------------------------------------------


def directory_version(out: Path) -> int | None:
    """The version of the run in ``out`` (None: no run), asserting it is whole."""
    if not out.exists():
        return None
    manifest = json.loads((out / MANIFEST_FILE).read_text(encoding="utf-8"))["files"]
    on_disk = {p.name for p in out.iterdir()} - {MANIFEST_FILE}
    assert on_disk == set(manifest), f"mixed directory: {sorted(on_disk)} vs {sorted(manifest)}"
    for name, entry in manifest.items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == entry["sha256"], name
    summary = json.loads((out / SUMMARY_FILE).read_text(encoding="utf-8"))
    result = load_result(out)
    assert summary["metadata"]["write_index"] == result.metadata["write_index"]
    return int(result.metadata["write_index"])


def start_writer(out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    writer = subprocess.Popen(
        [sys.executable, str(WRITER), str(out), *extra],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert writer.stdout is not None and writer.stdout.readline().strip() == "ready"
    return writer


def test_a_run_killed_anywhere_in_its_write_leaves_one_whole_run_or_none(tmp_path):
    rng = random.Random(20261215)
    out = tmp_path / "out"
    versions = []
    for _ in range(KILL_POINTS):
        writer = start_writer(out, "--replay-every", "3")
        time.sleep(rng.uniform(0.0, 1.0))  # a write takes ~0.05 s; the first replay ~1 s
        writer.send_signal(signal.SIGKILL)
        writer.wait()
        versions.append(directory_version(out))  # old run, new run or none; never mixed
    assert any(v is not None for v in versions)
    with run_directory(out, RUN_FILES):  # the next writer clears what the kills left
        pass
    assert stray_temporaries(out) == [] and not lock_path(out).exists()


def test_a_second_writer_to_the_same_out_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "out"
    writer = start_writer(out, "--hold", "30")
    try:
        assert writer.stdout.readline().strip() == "holding"
        with pytest.raises(OutputBusyError, match=f"PID {writer.pid}"):
            with run_directory(out, RUN_FILES):
                pass
        done = spaceslew("slew", "--plant", "modal", "--duration", "1", "--out", str(out))
        assert_one_line_refusal(done, 2, str(writer.pid), "--out")
    finally:
        writer.kill()
        writer.wait()
    assert not out.exists()  # the holder never finished: nothing, not half a run


def test_an_unwritable_out_is_found_before_the_run_and_named(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who may write anywhere (root)")
        done = spaceslew("slew", "--plant", "modal", "--out", str(locked / "run"))
        assert_one_line_refusal(done, 2, str(locked / "run"), "cannot")
        assert ".staging" not in done.stderr and "tmp" not in done.stderr.split(":")[-1]
    finally:
        locked.chmod(0o700)


def test_an_out_under_proc_is_refused_naming_it():
    done = spaceslew("slew", "--plant", "modal", "--out", "/proc/spaceslew-x")
    assert_one_line_refusal(done, 2, "/proc/spaceslew-x")


def test_a_directory_spaceslew_did_not_write_is_never_replaced(tmp_path, capsys):
    precious = tmp_path / "notes.txt"
    precious.write_text("mine", encoding="utf-8")
    assert main(["slew", "--plant", "modal", "--duration", "1", "--out", str(tmp_path)]) == 2
    assert "notes.txt" in capsys.readouterr().err and precious.read_text() == "mine"


def test_a_new_run_without_rerun_leaves_no_replay_of_the_old_one(tmp_path):
    out = tmp_path / "out"
    base = ["slew", "--plant", "modal", "--duration", "1", "--out", str(out)]
    assert main([*base, "--rerun"]) == 0 and (out / REPLAY_FILE).exists()
    assert main(base) == 0 and not (out / REPLAY_FILE).exists()


def test_run_files_name_the_replay_the_replay_writer_writes():
    assert REPLAY_FILE in RUN_FILES


# --- signals --------------------------------------------------------------------------------


def children_of(pid: int) -> set[int]:
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.add(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


#: Studies that run a process pool (robustness runs its batches in this process now:
#: test_a_stopped_batched_study_exits_in_one_line).
STUDIES = {
    "compare": ["compare", "--plant", "modal", "--workers", "2"],
    "tune": ["tune", "--samples", "8", "--max-evals", "4", "--workers", "2"],
}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize(
    ("study", "stop", "status"),
    [
        ("compare", signal.SIGTERM, 128 + signal.SIGTERM),
        ("tune", signal.SIGTERM, 128 + signal.SIGTERM),
        ("compare", signal.SIGHUP, 128 + signal.SIGHUP),
        ("compare", signal.SIGINT, 130),
    ],
)
def test_a_stopped_study_leaves_no_worker_behind(tmp_path, study, stop, status):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    argv = [*STUDIES[study], "--quiet"]
    if study == "tune":
        argv += ["--out", str(tmp_path / "tuned.toml")]
    parent = subprocess.Popen(
        [sys.executable, "-m", "spaceslew", *argv],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
        start_new_session=True,  # so that SIGINT can go to the group, as Ctrl-C does
    )
    deadline = time.monotonic() + 60.0
    workers: set[int] = set()
    while len(workers) < 2 and time.monotonic() < deadline and parent.poll() is None:
        time.sleep(0.05)
        workers = children_of(parent.pid)
    assert len(workers) >= 2, "the pool never started"
    if stop == signal.SIGINT:
        os.killpg(parent.pid, stop)  # the whole group, as a terminal's Ctrl-C
    else:
        parent.send_signal(stop)
    _, err = parent.communicate(timeout=30)
    gone = time.monotonic() + 1.0
    while any(alive(pid) for pid in workers) and time.monotonic() < gone:
        time.sleep(0.02)
    assert not any(alive(pid) for pid in workers), "a worker outlived its parent"
    assert parent.returncode == status, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


@pytest.mark.parametrize(("stop", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_stopped_batched_study_exits_in_one_line(stop, status):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    argv = ["robustness", "--plant", "modal", "--samples", "64", "--quiet"]
    parent = subprocess.Popen(
        [sys.executable, "-m", "spaceslew", *argv],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
        start_new_session=True,
    )
    time.sleep(3.0)  # into the batches (64 plants x 3 laws, tens of seconds)
    assert parent.poll() is None, "the study ended before the signal"
    os.killpg(parent.pid, stop)
    _, err = parent.communicate(timeout=30)
    assert parent.returncode == status, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
