"""Benchmark: physics steps per second, raw MuJoCo vs the closed loop, and the modal plant.

Prints one JSON object ``{"rows": [...]}``, one row per segment count N in 5, 10, 20, 40:
``n_segments``, ``timestep`` (s), ``raw_steps_per_s`` (``mj_step`` with ``nstep``, no
Python in the loop), ``closed_loop_steps_per_s`` (physics steps per second of a smooth
slew through the dm_control environment at a 1 kHz control rate), ``overhead``
(raw / closed loop), ``modal_rk4_steps_per_s`` and ``modal_zoh_steps_per_s`` (modal plant
integrator steps per second). Usage: ``python scripts/benchmark.py [--seconds S]``.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import mujoco

from spaceslew.control.base import Target
from spaceslew.control.registry import build_controller
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.sim.plants import MujocoPlant
from spaceslew.sim.scenario import FIG3_SETTINGS
from spaceslew.sim.simulate import slew

SEGMENT_COUNTS = (5, 10, 20, 40)
CONTROL_DT_S = 1e-3


def best_rate(measure, repeats: int = 3) -> float:
    """Steps per second: the best of ``repeats`` runs (least disturbed by the machine)."""
    return max(measure() for _ in range(repeats))


def raw_rate(plant: MujocoPlant, sim_seconds: float) -> float:
    model, data = plant.physics.model.ptr, plant.physics.data.ptr
    n = round(sim_seconds / model.opt.timestep)
    mujoco.mj_resetData(model, data)
    start = time.perf_counter()
    mujoco.mj_step(model, data, n)
    return n / (time.perf_counter() - start)


def closed_loop_rate(n_segments: int, sim_seconds: float) -> tuple[float, float]:
    target = Target()
    plant = MujocoPlant(
        DEFAULT_SPACECRAFT, target, -math.radians(15), 0.0, CONTROL_DT_S, n_segments
    )
    controller = build_controller("smooth", DEFAULT_SPACECRAFT, FIG3_SETTINGS)
    steps_per_control = round(CONTROL_DT_S / plant.timestep)
    start = time.perf_counter()
    slew(plant, controller, target, sim_seconds)
    elapsed = time.perf_counter() - start
    physics_steps = round(sim_seconds / CONTROL_DT_S) * steps_per_control
    return physics_steps / elapsed, best_rate(lambda: raw_rate(plant, sim_seconds))


def modal_rate(method: str, sim_seconds: float) -> float:
    model = build_modal_model(DEFAULT_SPACECRAFT)
    dt = CONTROL_DT_S if method == "zoh" else 2 * math.pi / float(model.omega[-1]) / 50
    plant = ModalPlant(model, dt, method=method)
    plant.reset(0.0, 0.0)
    n = round(sim_seconds / dt)

    def measure() -> float:
        start = time.perf_counter()
        for _ in range(n):
            plant.step(1.0)
        return n / (time.perf_counter() - start)

    return best_rate(measure)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    args = parser.parse_args()
    rk4, zoh = modal_rate("rk4", args.seconds), modal_rate("zoh", args.seconds)
    rows = []
    for n_segments in SEGMENT_COUNTS:
        closed, raw = closed_loop_rate(n_segments, args.seconds)
        plant_dt = MujocoPlant(
            DEFAULT_SPACECRAFT, Target(), 0.0, 0.0, CONTROL_DT_S, n_segments
        ).timestep
        rows.append(
            {
                "n_segments": n_segments,
                "timestep": plant_dt,
                "raw_steps_per_s": raw,
                "closed_loop_steps_per_s": closed,
                "overhead": raw / closed,
                "modal_rk4_steps_per_s": rk4,
                "modal_zoh_steps_per_s": zoh,
            }
        )
    print(json.dumps({"rows": rows}, indent=2))


if __name__ == "__main__":
    main()
