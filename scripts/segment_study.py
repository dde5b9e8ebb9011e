"""Segment-count study of the spring calibrations, and the default N from an error budget.

For N in :data:`COUNTS` segments per appendage, each spacecraft (default and a 0.5 kg tip
mass) and the ``per-hinge`` (default) and ``single-factor`` (the
reference) calibrations of :func:`spaceslew.models.mjcf.spacecraft_spec`:

* relative errors of antisymmetric modes 1-5 of the compiled model against the
  closed-form frequency equation, and of |V'| of modes 1-3 against the modal model
  (:func:`spaceslew.models.hinge_fit.model_errors`);
* the builder's timestep (0.75 of the RK4 limit of the chain's highest frequency) and
  the one a 1 kHz control loop uses (the largest at or below it dividing 1 ms,
  ``SpacecraftPhysics.for_control_period``);
* the cost, microseconds of wall time per simulated second of ``mujoco.mj_step`` at the
  1 kHz timestep (C loop, >= 2000 steps from a 1 cm first-mode deflection), median and
  [min, max] of :data:`REPEATS` (a shared 2-core machine: expect ~30 % noise);
* the wall time of the calibration (cold: caches cleared), median [min, max] of 5;
* with ``--validate``, for the rows that meet the frequency and |V'| budget and for the
  single-factor N = 20 reference: ``spaceslew validate`` (fig3, fig4, fig6 against the
  rotating modal reference): the worst hub-angle and elastic-energy differences, and
  whether every counted check passes.

The proposal: the smallest N whose default calibration meets the budget on both
spacecraft (modes 1-3 within ``--frequency-budget``, |V'| within
``--participation-budget``, and, with ``--validate``, every validate check passing and
the worst hub-angle and energy differences no larger than those of the single-factor
N = 20 reference model: more fidelity, not just enough), and its cost against that model.

Usage: ``OPENBLAS_NUM_THREADS=1 python scripts/segment_study.py [--validate] [--json]
[--from-json FILE]`` (~20 s; ~10 min with ``--validate``). One BLAS thread: a
multi-threaded BLAS stalls the small eigensolves when the other core is busy.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import time

import mujoco
import numpy as np

from spaceslew.models import hinge_fit, mjcf
from spaceslew.models.linearize import highest_frequency, mode_qpos
from spaceslew.models.timestep import substeps_for_period
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams

COUNTS = (6, 8, 10, 12, 13, 14, 16, 20)
CALIBRATIONS = ("per-hinge", "single-factor")
REFERENCE = (20, "single-factor")  # the reference model: single-factor springs, N = 20
N_FREQUENCIES = 5  # modes whose frequency error is reported
BUDGET_MODES = 3  # modes the budget applies to
REPEATS = 3
MIN_STEPS = 2000
TIP_M = 0.01  # m, first-mode tip deflection of the timed run
CONTROL_PERIOD_S = 1e-3  # the closed loop's rate
SPACECRAFT = {
    "default": DEFAULT_SPACECRAFT,
    "tip mass 0.5 kg": dataclasses.replace(DEFAULT_SPACECRAFT, tip_mass=0.5),
}


def step_costs_us(model: mujoco.MjModel, params: SpacecraftParams, n: int, dt: float) -> list:
    """Microseconds of wall time per simulated second of mj_step at timestep ``dt``."""
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    data.qpos[:] = mode_qpos(model, params.n_appendages, n, 1, TIP_M)
    steps = max(MIN_STEPS, math.ceil(1.0 / dt))
    mujoco.mj_step(model, data, 100)  # warm-up
    costs = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        mujoco.mj_step(model, data, steps)
        costs.append(1e6 * (time.perf_counter() - start) / (steps * dt))
    return costs


def calibration_wall_ms(params: SpacecraftParams, n: int, calibration: str) -> list:
    """ms, cold calibrations (their caches and the reference-mode cache cleared)."""
    times = []
    for _ in range(5):
        mjcf.spring_calibration.cache_clear()
        hinge_fit.reference_modes.cache_clear()
        start = time.perf_counter()
        mjcf.spring_calibration(params, n, calibration)
        times.append(1e3 * (time.perf_counter() - start))
    return times


def validation(params: SpacecraftParams, n: int, calibration: str) -> dict:
    """Worst hub-angle (deg) and energy differences of the counted validate checks."""
    from spaceslew.studies.validate import validate

    report = validate(params, n, calibration=calibration)
    counted = [c for c in report.checks if c.counted]

    def worst(quantity: str) -> float:
        return max(c.value for c in counted if c.quantity.startswith(quantity))

    return {
        "passed": report.passed,
        "hub_angle_deg": worst("max hub-angle"),
        "energy_rel": worst("elastic-energy"),
        "settle_s": worst("settle-time"),
    }


def row(params: SpacecraftParams, n: int, calibration: str) -> dict:
    model = mjcf.spacecraft_model(params, n, calibration=calibration)
    frequency, participation = hinge_fit.model_errors(model, params, n, N_FREQUENCIES)
    steps = substeps_for_period(highest_frequency(model), "RK4", CONTROL_PERIOD_S)
    record = mjcf.spring_calibration(params, n, calibration)
    return {
        "n_segments": n,
        "calibration": calibration,
        "method": record.method,
        "reason": record.reason,
        "frequency_error": [float(e) for e in frequency],
        "participation_error": [float(e) for e in participation[:BUDGET_MODES]],
        "timestep_s": float(model.opt.timestep),
        "control_timestep_s": CONTROL_PERIOD_S / steps,
        "cost_us_per_s": step_costs_us(model, params, n, CONTROL_PERIOD_S / steps),
        "calibration_ms": calibration_wall_ms(params, n, calibration),
    }


def meets_budget(entry: dict, frequency_budget: float, participation_budget: float) -> bool:
    """Modes 1-3 within the budgets, and validate passed if it was run."""
    frequency = np.abs(entry["frequency_error"][:BUDGET_MODES])
    participation = np.abs(entry["participation_error"][:BUDGET_MODES])
    within = bool(
        np.all(frequency <= frequency_budget) and np.all(participation <= participation_budget)
    )
    return within and entry.get("validate", {}).get("passed", True)


def run(validate: bool, frequency_budget: float, participation_budget: float) -> dict:
    """Spacecraft name -> rows (every N, both calibrations)."""
    results = {}
    for name, params in SPACECRAFT.items():
        rows = [row(params, n, c) for n in COUNTS for c in CALIBRATIONS]
        for entry in rows if validate else []:
            key = (entry["n_segments"], entry["calibration"])
            if key == REFERENCE or meets_budget(entry, frequency_budget, participation_budget):
                entry["validate"] = validation(params, *key)
        results[name] = rows
    return results


def no_worse(entry: dict, reference: dict) -> bool:
    """Validate's worst hub-angle and energy differences no larger than the reference
    model's on the same spacecraft (True where either was not validated)."""
    mine, theirs = entry.get("validate"), reference.get("validate")
    if mine is None or theirs is None:
        return True
    return all(mine[key] <= theirs[key] for key in ("hub_angle_deg", "energy_rel"))


def proposal(results: dict, frequency_budget: float, participation_budget: float) -> dict:
    """The smallest N whose default calibration meets the budget on every spacecraft and
    is no worse in validate than the reference there, with its and the reference's median
    cost per simulated second (worst spacecraft)."""

    def entries(n: int, calibration: str) -> list[dict]:
        return [
            e
            for rows in results.values()
            for e in rows
            if e["n_segments"] == n and e["calibration"] == calibration
        ]

    def acceptable(entry: dict) -> bool:
        reference = next(
            e
            for rows in results.values()
            if entry in rows
            for e in rows
            if (e["n_segments"], e["calibration"]) == REFERENCE
        )
        within = meets_budget(entry, frequency_budget, participation_budget)
        return within and no_worse(entry, reference)

    def cost(n: int, calibration: str) -> float:
        return max(statistics.median(e["cost_us_per_s"]) for e in entries(n, calibration))

    chosen = next(
        (n for n in COUNTS if all(acceptable(e) for e in entries(n, mjcf.DEFAULT_CALIBRATION))),
        None,
    )
    if chosen is None:
        return {"n_segments": None}
    return {
        "n_segments": chosen,
        "calibration": mjcf.DEFAULT_CALIBRATION,
        "cost_us_per_s": cost(chosen, mjcf.DEFAULT_CALIBRATION),
        "reference_cost_us_per_s": cost(*REFERENCE),
    }


def _percent(value: float) -> str:
    """A relative error in %: 2 significant digits below 1e-5 (round-off), else 3 decimals."""
    return f"{100 * value:+.1e}" if abs(value) < 1e-5 else f"{100 * value:+.3f}"


def _spread(values: list, digits: int = 0) -> str:
    return (
        f"{statistics.median(values):.{digits}f} "
        f"[{min(values):.{digits}f}, {max(values):.{digits}f}]"
    )


def _validate_cells(entry: dict) -> list[str]:
    check = entry.get("validate")
    if check is None:
        return ["", "", ""]
    verdict = "pass" if check["passed"] else "FAIL"
    return [f"{check['hub_angle_deg']:.4f}", f"{100 * check['energy_rel']:.1f}", verdict]


def markdown(rows: list[dict]) -> str:
    head = (
        ["N", "calibration"]
        + [f"f{i} %" for i in range(1, N_FREQUENCIES + 1)]
        + [f"V'{i} %" for i in range(1, BUDGET_MODES + 1)]
        + ["dt (ms)", "dt 1 kHz (ms)", "cost (us/s)", "calibration (ms)"]
        + ["hub diff (deg)", "energy diff %", "validate"]
    )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        label = r["calibration"] if r["method"] == r["calibration"] else "per-hinge -> single"
        cells = (
            [str(r["n_segments"]), label]
            + [_percent(v) for v in r["frequency_error"]]
            + [_percent(v) for v in r["participation_error"]]
            + [f"{1e3 * r['timestep_s']:.3g}", f"{1e3 * r['control_timestep_s']:.3g}"]
            + [_spread(r["cost_us_per_s"]), _spread(r["calibration_ms"], 1)]
            + _validate_cells(r)
        )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--validate", action="store_true", help="run validate on candidates")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--frequency-budget", type=float, default=1e-3, help="modes 1-3")
    parser.add_argument("--participation-budget", type=float, default=1e-2, help="|V'| 1-3")
    parser.add_argument("--from-json", help="format a saved --json result instead of running")
    args = parser.parse_args()
    budgets = (args.frequency_budget, args.participation_budget)
    if args.from_json:
        with open(args.from_json, encoding="utf-8") as handle:
            results = json.load(handle)["results"]
    else:
        results = run(args.validate, *budgets)
    choice = proposal(results, *budgets)
    if args.json:
        print(json.dumps({"results": results, "proposal": choice}, indent=1))
        return
    for name, rows in results.items():
        print(f"**{name}** (errors in %, cost: median [min, max] of {REPEATS})\n")
        print(markdown(rows) + "\n")
    print(
        f"Budget: modes 1-{BUDGET_MODES} within {100 * budgets[0]:g} %, |V'| within "
        f"{100 * budgets[1]:g} %, validate passing and no worse than single-factor "
        f"N = {REFERENCE[0]} (where run), both spacecraft."
    )
    if choice["n_segments"] is None:
        print("No N in the table meets the budget.")
        return
    print(
        f"Proposed default: N = {choice['n_segments']} ({choice['calibration']}), "
        f"{choice['cost_us_per_s']:.0f} us per simulated second at 1 kHz control, against "
        f"{choice['reference_cost_us_per_s']:.0f} for single-factor N = {REFERENCE[0]}."
    )


if __name__ == "__main__":
    main()
