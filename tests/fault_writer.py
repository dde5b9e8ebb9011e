"""A child process for tests/test_faults.py and scripts/fault_campaign.py: writes one run
directory after another into OUT until killed.

Usage: ``python tests/fault_writer.py OUT [--replay-every K] [--hold S]``. Prints
``ready`` once its result is computed (the kills are timed from then). Version ``k`` of
the run carries ``k`` in its metadata (``write_index``), so a reader can tell versions
apart; every K-th version also writes its replay (as ``--rerun`` does). With ``--hold S``
it writes once, holding the directory's lock for S seconds inside the write, then exits.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from spaceslew.cli.slew import RUN_FILES, save_run
from spaceslew.io.run_dir import run_directory
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run


def version(result: SlewResult, k: int) -> SlewResult:
    """``result`` marked as version ``k`` of the run."""
    return SlewResult(
        result.series,
        result.coordinate_name,
        result.coordinates,
        {**result.metadata, "write_index": k},
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out", type=Path)
    parser.add_argument("--replay-every", type=int, default=0)
    parser.add_argument("--hold", type=float, default=None)
    args = parser.parse_args()
    result = run(rest_to_rest(15.0, plant="modal", duration=4.0))
    print("ready", flush=True)
    k = 0
    while True:
        with_replay = args.replay_every > 0 and k % args.replay_every == 1
        with run_directory(args.out, RUN_FILES) as staging:
            save_run(version(result, k), staging, with_replay)
            if args.hold is not None:
                print("holding", flush=True)
                time.sleep(args.hold)
        if args.hold is not None:
            return
        k += 1


if __name__ == "__main__":
    sys.exit(main())
