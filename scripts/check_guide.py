"""Run docs/evaluate.md as written: every ``spaceslew ...`` line of its ``sh`` blocks.

    python scripts/check_guide.py                  # every step (CI: .ci/run)
    python scripts/check_guide.py --only validate  # the named steps only

Each command runs in a scratch directory that sees the checkout's ``examples/`` (outputs
land in scratch) and must exit with the status the guide gives (0, or the ``# exit N``
written after it) and print its verdict. The test suite runs the guide's cheap steps
(``tests/test_evaluate_guide.py``); the steps in :data:`SLOW_STEPS` fly whole studies
(80 s for ``validate`` on 2 idle cores, 20-30 s for each of the others) and run here.
Exit 1 if any step does not do what the guide says.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shlex
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "evaluate.md"
_BLOCK = re.compile(r"^```sh\n(.*?)^```", re.DOTALL | re.MULTILINE)
_EXIT = re.compile(r"#\s*exit (\d+)")
#: The guide's steps that are whole studies: run by this script, not by the test suite.
SLOW_STEPS = frozenset({"validate", "compare", "limits", "tolerance"})


def guide_commands(text: str) -> list[tuple[list[str], int]]:
    """(argv after ``spaceslew``, expected exit status) of every command in the guide."""
    commands = []
    for block in _BLOCK.findall(text):
        for line in block.splitlines():
            if not line.startswith("spaceslew "):
                continue
            command, _, comment = line.partition("#")
            expected = _EXIT.search("#" + comment) if comment else None
            commands.append((shlex.split(command)[1:], int(expected.group(1)) if expected else 0))
    return commands


def scratch_directory(parent: Path) -> Path:
    """A directory under ``parent`` whose ``examples/`` is the checkout's."""
    directory = Path(tempfile.mkdtemp(prefix="guide-", dir=parent))
    (directory / "examples").symlink_to(ROOT / "examples")
    return directory


def run_step(argv: list[str], status: int, workdir: Path) -> str | None:
    """Run one guide command in ``workdir``: None if it did what the guide says, else why."""
    from spaceslew.cli import main

    out, err = io.StringIO(), io.StringIO()
    previous = Path.cwd()
    os.chdir(workdir)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            got = main(argv)
    except SystemExit as stop:  # argparse's refusals exit 2 from inside main
        got = stop.code
    finally:
        os.chdir(previous)
    if got != status:
        return f"exit {got}, the guide says {status}: {err.getvalue().strip()[-500:]}"
    if not out.getvalue().strip():
        return "printed nothing (every step prints its verdict)"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", metavar="STEP", help="run only these steps")
    args = parser.parse_args(argv)
    commands = guide_commands(GUIDE.read_text(encoding="utf-8"))
    steps = {command[0] for command, _ in commands}
    unknown = sorted(set(args.only or ()) - steps)
    if unknown:
        parser.error(f"--only: no step {unknown} in {GUIDE.name}; its steps: {sorted(steps)}")
    failures = 0
    with tempfile.TemporaryDirectory() as scratch:
        workdir = scratch_directory(Path(scratch))
        for command, status in commands:
            if args.only and command[0] not in args.only:
                continue
            start = time.perf_counter()
            problem = run_step(command, status, workdir)
            wall_s = time.perf_counter() - start
            verdict = "ok" if problem is None else f"FAIL: {problem}"
            print(f"{command[0]:10s} {wall_s:7.1f} s  {verdict}", flush=True)
            failures += problem is not None
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
