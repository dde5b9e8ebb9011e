"""Per-call time of every registered law on the scalar path, and a modal closed loop.

Prints JSON: for each law the median over ``--repeats`` runs of the time per
``controller(t, measurement)`` call (us) over a 15 deg rest-to-rest slew's first
``--calls`` control steps on the exact rigid body, and the wall time per control step of
a modal (ZOH) smooth slew (plant and law built before the clock starts). Used to check
that the batch-capable laws did not slow the scalar per-step path: run it alternately
on main and on the branch (``PYTHONPATH=/path/to/checkout``) so both see the same load.
Usage: ``python scripts/law_call_timing.py [--calls N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from spaceslew.control.base import Measurement, Target
from spaceslew.control.registry import build_controller, law_names
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import build_plant, slew

DT_S = 1e-3


def per_call_us(law: str, calls: int) -> float:
    """us per call of ``law`` along a rigid-body slew driven by its own torque."""
    controller = build_controller(law, DEFAULT_SPACECRAFT, {}, DT_S)
    inertia = DEFAULT_SPACECRAFT.total_inertia
    angle, rate = -math.radians(15.0), 0.0
    controller.plan(0.0, Measurement(angle, rate), Target())
    modal = law == "lqr-modal"
    if modal:
        from spaceslew.control.base import ModalMeasurement

    elapsed = 0.0
    for k in range(calls):
        m = Measurement(angle, rate)
        if modal:
            root = math.sqrt(inertia)
            m = ModalMeasurement(angle, rate, (root * angle, 0.0), (root * rate, 0.0))
        start = time.perf_counter()
        u = controller(k * DT_S, m)
        elapsed += time.perf_counter() - start
        rate += u / inertia * DT_S
        angle += rate * DT_S
    return 1e6 * elapsed / calls


def modal_loop_us(seconds: float) -> float:
    """us per control step of a modal (ZOH) smooth slew, the plant and law built first."""
    scenario = rest_to_rest(15.0, plant="modal", duration=seconds)
    target = Target()
    controller = build_controller(scenario.law, scenario.spacecraft, scenario.settings, DT_S)
    plant = build_plant(scenario, target)
    start = time.perf_counter()
    slew(plant, controller, target, seconds)
    return 1e6 * (time.perf_counter() - start) / round(seconds / DT_S)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rows = {}
    for law in law_names():
        calls = args.calls // 10 if law == "lqr-modal" else args.calls
        samples = [per_call_us(law, calls) for _ in range(args.repeats)]
        rows[law] = {
            "median_us": statistics.median(samples),
            "min_us": min(samples),
            "max_us": max(samples),
        }
    loop = [modal_loop_us(3.0) for _ in range(args.repeats)]
    rows["modal_smooth_loop_per_step"] = {
        "median_us": statistics.median(loop),
        "min_us": min(loop),
        "max_us": max(loop),
    }
    print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
