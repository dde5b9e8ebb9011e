"""Hostile cases against the campaign surfaces, for tests/test_campaign_hardening.py and
scripts/hostile_campaign.py: campaign and rerun directories, options, spec rules, input
files, cost, Dask addresses. Each case sets up a directory, runs the CLI in this process
and says whether the outcome is the expected one: a correct result (and, for a
restarted campaign, rows equal to an untouched campaign's), or one line on stderr with
exit 2 holding the expected words, with user files untouched.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from spaceslew.cli import main
from spaceslew.io.run_dir import save_manifest

BASE = """[campaign]
samples = 8
seed = 7
plant = "modal"
law = "smooth"
angle_deg = 15.0
chunk = 4
duration = 2.0
[settings]
T1 = 0.35
[dispersions.flexural_rigidity]
kind = "uniform"
relative = 0.2
"""
#: s, the longest a case may take before it counts as a hang.
CASE_TIMEOUT_S = 120


@dataclass
class Case:
    """``argv(tmp)`` run in ``tmp``; ``words`` must be in the one error line (exit 2),
    or ``ok`` the run succeeds; ``after(tmp)`` then checks what is left (None: fine)."""

    cls: str
    name: str
    argv: Callable[[Path], list[str]]
    ok: bool = False
    words: tuple[str, ...] = ()
    after: Callable[[Path], str | None] = field(default=lambda tmp: None)


def cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            status = exc.code if isinstance(exc.code, int) else 1
    return status, out.getvalue(), err.getvalue()


def run_case(case: Case, tmp: Path) -> str | None:
    """None if ``case`` held, else what went wrong."""
    cwd = os.getcwd()
    os.chdir(tmp)
    signal.signal(signal.SIGALRM, _hang)
    signal.alarm(CASE_TIMEOUT_S)
    try:
        started = time.monotonic()
        status, _, err = cli(case.argv(tmp))
        elapsed = time.monotonic() - started
    except _HangError:
        return f"hung for {CASE_TIMEOUT_S} s"
    finally:
        signal.alarm(0)
        os.chdir(cwd)
    lines = [line for line in err.splitlines() if "error" in line or "Traceback" in line]
    if case.ok and status != 0:
        return f"exit {status}: {err.strip()[:300]}"
    if not case.ok:
        if status != 2 or len(lines) != 1 or "Traceback" in err:
            return f"exit {status}, {len(lines)} error lines: {err.strip()[:300]}"
        missing = [w for w in case.words if w not in lines[0]]
        if missing:
            return f"{missing} not in: {lines[0][:300]}"
        if len(lines[0]) > 1000:
            return f"an error line of {len(lines[0])} characters"
    problem = case.after(tmp)
    return None if problem is None else f"{problem} ({elapsed:.1f} s)"


class _HangError(Exception):
    pass


def _hang(signum: int, frame: object) -> None:
    raise _HangError


# --- fixtures: a finished campaign, a run directory, a user's directory ---------------------

_CACHE: dict[str, Path] = {}


def spec_file(tmp: Path, text: str = BASE, name: str = "spec.toml") -> str:
    (tmp / name).write_text(text, encoding="utf-8")
    return str(tmp / name)


def finished(tmp: Path, name: str = "c", keep: int = 0) -> Path:
    """A finished campaign of BASE at ``tmp/name`` (copied from one made once)."""
    key = f"campaign{keep}"
    if key not in _CACHE:
        root = _cache_root()
        argv = ["campaign", spec_file(root), "--out", str(root / key), "--no-progress"]
        assert cli([*argv, "--keep-series", str(keep)] if keep else argv)[0] == 0
        _CACHE[key] = root / key
    shutil.copytree(_CACHE[key], tmp / name, symlinks=True)
    return tmp / name


def _cache_root() -> Path:
    root = Path(os.environ.get("SPACESLEW_CASES_CACHE", "/tmp")) / f"cases-{os.getpid()}"
    root.mkdir(parents=True, exist_ok=True)
    return root


def run_dir(tmp: Path, name: str = "r") -> Path:
    if "run" not in _CACHE:
        root = _cache_root()
        assert (
            cli(["slew", "--plant", "modal", "--duration", "1", "--out", str(root / "_run")])[0]
            == 0
        )
        _CACHE["run"] = root / "_run"
    shutil.copytree(_CACHE["run"], tmp / name)
    return tmp / name


def user_dir(tmp: Path, *names: str, name: str = "u") -> Path:
    directory = tmp / name
    directory.mkdir()
    for n in names:
        (directory / n).write_text("mine", encoding="utf-8")
    return directory


def untouched(directory: str, *names: str) -> Callable[[Path], str | None]:
    def check(tmp: Path) -> str | None:
        for n in names:
            if (tmp / directory / n).read_text(encoding="utf-8") != "mine":
                return f"{directory}/{n} was changed"
        return None

    return check


def same_rows(directory: str = "c") -> Callable[[Path], str | None]:
    """The campaign in ``tmp/directory`` has exactly the untouched campaign's rows."""

    def check(tmp: Path) -> str | None:
        reference = pd.read_parquet(_CACHE["campaign0"] / "runs.parquet")
        try:
            rows = pd.read_parquet(tmp / directory / "runs.parquet")
            pd.testing.assert_frame_equal(rows, reference, check_exact=True)
        except (AssertionError, OSError, ValueError) as exc:
            return f"rows differ: {str(exc)[:200]}"
        return None

    return check


def relist(directory: Path, *names: str) -> None:
    """Enter ``names``' current bytes in ``directory``'s manifest (a user who edits the
    manifest too)."""
    from spaceslew.io.run_dir import file_entry, read_manifest

    manifest = read_manifest(directory)
    files = dict(manifest["files"])
    for n in names:
        files[n] = file_entry(directory / n)
    save_manifest(directory, "campaign", files)


def chunk(directory: Path, k: int = 1) -> Path:
    return sorted((directory / "chunks" / "smooth").glob("0*.parquet"))[k]


def _edit(path: Path, old: str, new: str) -> None:
    path.write_text(path.read_text(encoding="utf-8").replace(old, new), encoding="utf-8")


def _campaign(tmp: Path, out: str = "c", *extra: str) -> list[str]:
    return ["campaign", spec_file(tmp), "--out", str(tmp / out), "--no-progress", *extra]


def _rerun(tmp: Path, directory: str = "c", out: str = "r2", *extra: str) -> list[str]:
    return [
        "campaign",
        "rerun",
        str(tmp / directory),
        "--index",
        "3",
        "--out",
        str(tmp / out),
        *extra,
    ]
