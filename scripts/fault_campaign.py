"""The long versions of the kill trials of tests/test_faults.py and
tests/test_campaign_faults.py.

Run mode (the default): the kill test of single runs with ``SPACESLEW_FAULT_KILLS``
random SIGKILL points (default 200) and the concurrent-writer test; it fails on the
first mixed directory.

Campaign mode (``--campaign``): KILLS random SIGKILLs of a process running small
campaigns and reruns one after another (tests/campaign_kills.py); after each, every
campaign directory must be spaceslew's and, restarted, give exactly an uninterrupted
campaign's rows, and every rerun directory must be absent or one whole run.

    python scripts/fault_campaign.py [KILLS]
    python scripts/fault_campaign.py --campaign [KILLS]
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_mode(kills: int) -> int:
    env = {**os.environ, "SPACESLEW_FAULT_KILLS": str(kills), "PYTHONPATH": str(ROOT)}
    tests = [
        "tests/test_faults.py::test_a_run_killed_anywhere_in_its_write_leaves_one_whole_run_or_none",
        "tests/test_faults.py::test_a_second_writer_to_the_same_out_is_refused_naming_the_first",
    ]
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests],
        cwd=ROOT,
        env=env,
    )
    print(f"{kills} kill points, {time.perf_counter() - start:.0f} s, exit {done.returncode}")
    return done.returncode


def campaign_mode(kills: int) -> int:
    sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]
    os.environ.setdefault("MPLBACKEND", "Agg")
    from campaign_kills import kill_trial

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as base:
        counts = kill_trial(Path(base), kills)
    print(f"{kills} kills, {time.perf_counter() - start:.0f} s")
    for what, n in sorted(counts.items()):
        print(f"  {what}: {n}")
    print("no mixed or lost directory")
    return 0


def main() -> int:
    argv = sys.argv[1:]
    if argv and argv[0] == "--campaign":
        return campaign_mode(int(argv[1]) if len(argv) > 1 else 100)
    return run_mode(int(argv[0]) if argv else 200)


if __name__ == "__main__":
    sys.exit(main())
