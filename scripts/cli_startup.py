"""Start-up time of ``spaceslew --help`` and of every subcommand's ``--help``.

Runs each command ``--repeat`` times in a fresh interpreter (``python -m spaceslew``, the
interpreter running this script, with this checkout first on the path) and prints the
minimum, median and maximum wall time and the median CPU time (user + system of the
child), next to two baselines measured the same way in the same run: the bare
interpreter (``-c pass``) and ``import numpy``. On a shared, loaded machine the wall
times stretch with the load; the CPU times and the ratios to the baselines do less.

    python scripts/cli_startup.py [--repeat 7]

The target is 0.3 s per command (README); the script exits 1 if a median
is above ``--limit``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from spaceslew.cli import SUBCOMMANDS  # noqa: E402  (after the path is set)
from spaceslew.io.table import format_table  # noqa: E402

#: s, the start-up budget of a --help.
LIMIT_S = 0.3


def run_times(argv: list[str], repeat: int) -> tuple[list[float], list[float]]:
    """s, the wall and CPU times of ``argv`` run ``repeat`` times (its output discarded)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    walls, cpus = [], []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, env=env, cwd=ROOT)
        walls.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return walls, cpus


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs per command (default: 7)")
    parser.add_argument(
        "--limit", type=float, default=LIMIT_S, help=f"s, median budget (default: {LIMIT_S})"
    )
    args = parser.parse_args()
    python = sys.executable
    rows = [
        ("python -c pass (baseline)", [python, "-c", "pass"]),
        ("python -c 'import numpy' (baseline)", [python, "-c", "import numpy"]),
        ("spaceslew --help", [python, "-m", "spaceslew", "--help"]),
        ("spaceslew --version", [python, "-m", "spaceslew", "--version"]),
        *(
            (f"spaceslew {name} --help", [python, "-m", "spaceslew", name, "--help"])
            for name in SUBCOMMANDS
        ),
    ]
    table, over = [], []
    for label, argv in rows:
        times, cpu = run_times(argv, args.repeat)
        median = statistics.median(times)
        spread = (min(times), median, max(times), statistics.median(cpu))
        table.append([label, *(f"{t:.3f}" for t in spread)])
        if label.startswith("spaceslew") and median > args.limit:
            over.append(label)
    print(f"{args.repeat} runs each, {python}, load average {os.getloadavg()[0]:.1f}")
    head = ["command", "wall min (s)", "wall median (s)", "wall max (s)", "CPU median (s)"]
    print(format_table(head, table))
    if over:
        print(f"over the {args.limit} s budget: {', '.join(over)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
