"""A hostile trial of the campaign surfaces: every case of tests/campaign_case_table.py
(campaign and rerun directories, options, spec rules, input files, cost, Dask
addresses), then ``SPACESLEW_SPEC_EXAMPLES`` (default 200) hypothesis-drawn campaign
specs, each refused in one line or run with plausible rows. Prints each class's count
and every case that did not hold.

    python scripts/hostile_campaign.py [--examples N]
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--examples", type=int, default=200)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    os.environ.setdefault("MPLBACKEND", "Agg")
    from campaign_case_table import all_cases, release_locks
    from campaign_cases import run_case

    counts: collections.Counter = collections.Counter()
    failures = []
    started = time.perf_counter()
    for case in all_cases():
        with tempfile.TemporaryDirectory() as tmp:
            problem = run_case(case, Path(tmp))
            release_locks()
        counts[(case.cls, problem is None)] += 1
        if problem is not None:
            failures.append(f"[{case.cls}] {case.name}: {problem}")
            print("FAILED", failures[-1], flush=True)
    spec_counts = _specs(args.examples, failures)
    print(f"\n{time.perf_counter() - started:.0f} s")
    for cls in dict.fromkeys(c for c, _ in counts):
        print(f"{cls}: {counts[(cls, True)]} held, {counts[(cls, False)]} not")
    print(f"hypothesis specs: {dict(spec_counts)}")
    print(f"{len(failures)} failures")
    for failure in failures:
        print(" ", failure)
    return 1 if failures else 0


def _specs(examples: int, failures: list[str]) -> collections.Counter:
    from hypothesis import HealthCheck, given, settings
    from test_campaign_specs import campaign_document, check_document

    counts: collections.Counter = collections.Counter()

    @settings(max_examples=examples, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))  # fmt: skip
    @given(campaign_document())
    def trial(document: dict) -> None:
        counts[check_document(document)] += 1

    try:
        trial()
    except Exception as exc:  # noqa: BLE001 - a failing example is a finding
        failures.append(f"[hypothesis specs] {type(exc).__name__}: {str(exc)[:400]}")
        counts["failed"] += 1
    return counts


if __name__ == "__main__":
    sys.exit(main())
