"""The adaptive law's campaign against the same campaign of ``smooth``, back to back.

Runs a campaign TOML (default ``examples/adaptive_box_1000.toml``: 1,000 runs of the box,
ideal sensors, 15 deg, one batch) once with ``adaptive-time-optimal`` and once with
``smooth``, ``--repeats`` times, in this process, and prints each campaign's wall and
CPU time, their ratio, and the adaptive law's settle statistics over each run's own
``t_rigid`` (pass fractions, median, p90, max).

``python scripts/adaptive_speed.py [TOML] [--repeats 3] [--samples N] [--limit 1.10]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from spaceslew.studies.campaign import RUNS_FILE, run_campaign
from spaceslew.studies.campaign_spec import load_spec

LAWS = ("adaptive-time-optimal", "smooth")


def timed(spec, law: str) -> tuple[float, float, pd.DataFrame]:
    """(wall s, CPU s, runs table) of ``spec`` flown with ``law`` alone."""
    one = spec.with_overrides(laws=(law,))
    with tempfile.TemporaryDirectory() as out:
        wall, cpu = time.perf_counter(), time.process_time()
        run_campaign(one, out, progress=False, force=True)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        runs = pd.read_parquet(Path(out) / RUNS_FILE)
    return wall, cpu, runs


def summary(runs: pd.DataFrame, limits: list[float]) -> str:
    ratio = (runs["settle_time"] / runs["t_rigid"]).fillna(np.inf).to_numpy()
    parts = [f"{np.mean(ratio <= lim):.1%} within {lim:g}" for lim in limits]
    q = np.quantile(ratio, [0.5, 0.9])
    ok = np.mean(runs["status"] == "ok")
    return (
        f"{len(ratio)} runs, status ok {ok:.1%}; " + ", ".join(parts)
        + f"; median {q[0]:.4f}, p90 {q[1]:.4f}, max {np.max(ratio):.4f}"
    )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("toml", nargs="?", default="examples/adaptive_box_1000.toml")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--samples", type=int, default=None)
    parser.add_argument("--limit", type=float, nargs="+", default=[1.06, 1.10])
    parser.add_argument("--adaptive-only", action="store_true")
    args = parser.parse_args()
    spec = load_spec(args.toml).with_overrides(samples=args.samples)
    ratios = []
    for repeat in range(args.repeats):
        times = {}
        for law in LAWS[:1] if args.adaptive_only else LAWS:
            wall, cpu, runs = timed(spec, law)
            times[law] = (wall, cpu)
            text = summary(runs, args.limit) if law == LAWS[0] else f"{len(runs)} runs"
            print(f"repeat {repeat} {law}: wall {wall:.1f} s, CPU {cpu:.1f} s; {text}", flush=True)
        if len(times) == 2:
            ratio = times[LAWS[0]][0] / times[LAWS[1]][0]
            ratios.append(ratio)
            cpu_ratio = times[LAWS[0]][1] / times[LAWS[1]][1]
            print(
                f"repeat {repeat}: wall ratio {ratio:.2f}, CPU ratio {cpu_ratio:.2f}", flush=True
            )
    if len(ratios) > 1:
        print(
            f"wall ratio over {len(ratios)} repeats: median {statistics.median(ratios):.2f}, "
            f"{min(ratios):.2f}-{max(ratios):.2f}"
        )


if __name__ == "__main__":
    main()
