"""Benchmark: closed-loop cost of the 15 deg smooth slew, reference model against the default.

The Fig 3 smooth law (15 deg rest-to-rest, 1 kHz control) on the MuJoCo plant, built as
``spaceslew slew`` builds it (``MujocoPlant`` through the dm_control environment, the
loop of ``spaceslew.sim.simulate.slew``), for two models: the reference
(single-factor springs, N = 20) and the default (per-hinge springs,
``DEFAULT_N_SEGMENTS``). Each run simulates ``--seconds`` (default 5 s); the models run
alternately, ``--repeats`` times each (default 5), so a busy spell of the machine hits
both. Reported: wall seconds per simulated second, median and [min, max] per model, and
the ratio of the medians. Model building is not timed (the calibration is cached).

Usage: ``OPENBLAS_NUM_THREADS=1 python scripts/slew_cost_benchmark.py [--seconds S]
[--repeats R] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from spaceslew.control.base import Target
from spaceslew.control.registry import build_controller
from spaceslew.models.mjcf import DEFAULT_CALIBRATION, DEFAULT_N_SEGMENTS
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.plants import MujocoPlant
from spaceslew.sim.scenario import FIG3_SETTINGS
from spaceslew.sim.simulate import slew

CONTROL_DT_S = 1e-3
MODELS = {
    "reference: single-factor, N = 20": (20, "single-factor"),
    f"default: {DEFAULT_CALIBRATION}, N = {DEFAULT_N_SEGMENTS}": (
        DEFAULT_N_SEGMENTS,
        DEFAULT_CALIBRATION,
    ),
}


def wall_per_simulated_s(n_segments: int, calibration: str, seconds: float) -> float:
    """s of wall time per simulated s of one closed-loop slew (plant built untimed)."""
    target = Target()
    plant = MujocoPlant(
        DEFAULT_SPACECRAFT,
        target,
        -math.radians(15.0),
        0.0,
        CONTROL_DT_S,
        n_segments,
        calibration=calibration,
    )
    controller = build_controller("smooth", DEFAULT_SPACECRAFT, FIG3_SETTINGS, CONTROL_DT_S)
    start = time.perf_counter()
    slew(plant, controller, target, seconds)
    return (time.perf_counter() - start) / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated s per run")
    parser.add_argument("--repeats", type=int, default=5, help="runs per model")
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args()
    for n, calibration in MODELS.values():  # warm-up: build and cache both models
        wall_per_simulated_s(n, calibration, 0.1)
    costs: dict[str, list[float]] = {name: [] for name in MODELS}
    for _ in range(args.repeats):
        for name, (n, calibration) in MODELS.items():
            costs[name].append(wall_per_simulated_s(n, calibration, args.seconds))
    medians = {name: statistics.median(values) for name, values in costs.items()}
    reference, default = list(medians.values())
    if args.json:
        print(
            json.dumps(
                {"costs_s_per_s": costs, "ratio_reference_over_default": reference / default}
            )
        )
        return
    for name, values in costs.items():
        print(
            f"{name}: {medians[name]:.4f} s per simulated s "
            f"[{min(values):.4f}, {max(values):.4f}], {len(values)} runs of {args.seconds:g} s"
        )
    print(f"ratio reference / default (medians): {reference / default:.2f}")


if __name__ == "__main__":
    main()
