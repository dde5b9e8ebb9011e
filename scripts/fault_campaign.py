"""The long version of the kill campaign of tests/test_faults.py (issue 14).

Runs the kill test with ``SPACESLEW_FAULT_KILLS`` random SIGKILL points (default 200)
and the concurrent-writer test, and prints how many kill points left the old run, the
new run or nothing (never a mixed directory; the test fails on the first one).

    python scripts/fault_campaign.py [KILLS]
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    kills = int(sys.argv[1]) if len(sys.argv) > 1 else 200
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


if __name__ == "__main__":
    sys.exit(main())
