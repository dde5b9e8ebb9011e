"""Benchmark: physics steps per second, raw MuJoCo vs the closed loop, and the modal plant.

Prints each row as one JSON line on stdout the moment it is measured (JSON Lines: the
whole run takes over 10 minutes). Section ``single`` (``"section": "single"``),
one row per segment count N in 5, 10, 20, 40:
``n_segments``, ``timestep`` (s), ``raw_steps_per_s`` (``mj_step`` with ``nstep``, no
Python in the loop), ``closed_loop_steps_per_s`` (physics steps per second of a smooth
slew through the dm_control environment at a 1 kHz control rate), ``overhead``
(raw / closed loop), ``modal_rk4_steps_per_s`` and ``modal_zoh_steps_per_s`` (modal plant
integrator steps per second).

Section ``batch``, one row per N in ``--batch-segments`` (10, 20) and nsim in
``--nsim`` (1, 64, 512, 2048): ``threads`` (MuJoCo threads, all cores by default),
``closed_loop_sim_steps_per_s`` (physics steps summed over the runs, per second, of a
batched smooth slew: ``BatchMujocoPlant`` + the batch law + the batch loop's metrics),
``open_loop_sim_steps_per_s`` (``Batch.step`` alone, the same threads and steps, torque
held), ``single_thread_steps_per_s`` (``mj_step`` of one model with ``nstep``, one
thread) and ``per_run_loop_steps_per_s`` (today's per-run loop through dm_control, as
in section ``single``). Section ``modal_batch``: ``nsim``, ``sim_steps_per_s`` (control
steps summed over the runs, per second, of a batched smooth slew on ``BatchModalPlant``,
ZOH, 1 kHz). Every figure is the best of ``--repeats``; compare them as ratios within
one run (the machine may be shared).
Usage: ``python scripts/benchmark.py [--seconds S] [--sections single batch modal_batch]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Iterator

import mujoco
import numpy as np
from threadpoolctl import threadpool_limits

from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.control.registry import build_controller
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.batch_mujoco import BatchMujocoPlant
from spaceslew.sim.plants import MujocoPlant
from spaceslew.sim.scenario import FIG3_SETTINGS
from spaceslew.sim.simulate import slew

SEGMENT_COUNTS = (5, 10, 20, 40)
CONTROL_DT_S = 1e-3
BATCH_SEGMENTS = (10, 20)
BATCH_NSIM = (1, 64, 512, 2048)
#: physics steps (summed over the runs) per batch measurement, and the bounds on its
#: control periods (a batch of one would otherwise fly for minutes)
BATCH_STEP_BUDGET = 400_000
BATCH_PERIODS = (20, 1000)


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


def _batch_inputs(nsim: int) -> tuple[list, np.ndarray]:
    return [DEFAULT_SPACECRAFT] * nsim, -np.radians(np.linspace(10.0, 20.0, nsim))


def batch_rates(n_segments: int, nsim: int, threads: int, repeats: int) -> dict[str, float]:
    """Closed-loop and open-loop batch physics steps per second (summed over the runs)."""
    crafts, e0 = _batch_inputs(nsim)
    plant = BatchMujocoPlant(crafts, e0, np.zeros(nsim), CONTROL_DT_S, n_segments, threads)
    substeps = int(plant.substeps[0])
    periods = int(np.clip(BATCH_STEP_BUDGET // (nsim * substeps), *BATCH_PERIODS))
    seconds = periods * CONTROL_DT_S
    settings = [dict(FIG3_SETTINGS)] * nsim
    inertia = np.full(nsim, DEFAULT_SPACECRAFT.total_inertia)

    def closed() -> float:
        law = build_batch_controller("smooth", crafts, settings, CONTROL_DT_S)
        start = time.perf_counter()
        run_batch(plant, law, Target(), seconds, DEFAULT_SPACECRAFT.max_torque, inertia)
        return nsim * (periods + 1) * substeps / (time.perf_counter() - start)

    def open_loop() -> float:
        plant.reset()
        plant.batch.ctrl[:, 0] = 1.0
        start = time.perf_counter()
        for _ in range(periods + 1):
            plant.batch.step(None, substeps, mujoco.mjtStage.mjSTAGE_VEL.value)
        return nsim * (periods + 1) * substeps / (time.perf_counter() - start)

    return {
        "closed_loop_sim_steps_per_s": best_rate(closed, repeats),
        "open_loop_sim_steps_per_s": best_rate(open_loop, repeats),
    }


def single_thread_rate(n_segments: int, sim_seconds: float, repeats: int) -> float:
    """``mj_step`` steps per second of one model on one thread."""
    plant = MujocoPlant(DEFAULT_SPACECRAFT, Target(), 0.0, 0.0, CONTROL_DT_S, n_segments)
    return best_rate(lambda: raw_rate(plant, sim_seconds), repeats)


def modal_batch_rate(nsim: int, repeats: int) -> float:
    """Control steps per second, summed over the runs, of a batched modal smooth slew."""
    crafts, e0 = _batch_inputs(nsim)
    plant = BatchModalPlant(crafts, e0, np.zeros(nsim), CONTROL_DT_S)
    periods = int(np.clip(4 * BATCH_STEP_BUDGET // nsim, 200, 4000))
    inertia = np.full(nsim, DEFAULT_SPACECRAFT.total_inertia)

    def measure() -> float:
        law = build_batch_controller("smooth", crafts, [dict(FIG3_SETTINGS)] * nsim, CONTROL_DT_S)
        start = time.perf_counter()
        run_batch(plant, law, Target(), periods * CONTROL_DT_S, 5.0, inertia)
        return nsim * (periods + 1) / (time.perf_counter() - start)

    return best_rate(measure, repeats)


def batch_rows(args: argparse.Namespace) -> Iterator[dict]:
    threads = args.threads or os.cpu_count() or 1
    for n_segments in args.batch_segments:
        single = single_thread_rate(n_segments, 2.0, args.repeats)
        per_run, _ = closed_loop_rate(n_segments, 2.0)
        for nsim in args.nsim:
            print(f"batch: N = {n_segments}, nsim = {nsim}", file=sys.stderr, flush=True)
            rates = batch_rates(n_segments, nsim, threads, args.repeats)
            yield {
                "section": "batch",
                "n_segments": n_segments,
                "nsim": nsim,
                "threads": threads,
                **rates,
                "single_thread_steps_per_s": single,
                "per_run_loop_steps_per_s": per_run,
            }


def single_rows(args: argparse.Namespace) -> Iterator[dict]:
    rk4, zoh = modal_rate("rk4", args.seconds), modal_rate("zoh", args.seconds)
    for n_segments in SEGMENT_COUNTS:
        closed, raw = closed_loop_rate(n_segments, args.seconds)
        plant_dt = MujocoPlant(
            DEFAULT_SPACECRAFT, Target(), 0.0, 0.0, CONTROL_DT_S, n_segments
        ).timestep
        yield {
            "section": "single",
            "n_segments": n_segments,
            "timestep": plant_dt,
            "raw_steps_per_s": raw,
            "closed_loop_steps_per_s": closed,
            "overhead": raw / closed,
            "modal_rk4_steps_per_s": rk4,
            "modal_zoh_steps_per_s": zoh,
        }


def modal_batch_rows(args: argparse.Namespace) -> Iterator[dict]:
    for n in args.nsim:
        yield {
            "section": "modal_batch",
            "nsim": n,
            "sim_steps_per_s": modal_batch_rate(n, args.repeats),
        }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    parser.add_argument(
        "--sections", nargs="+", default=["single", "batch", "modal_batch"],
        choices=["single", "batch", "modal_batch"],
    )  # fmt: skip
    parser.add_argument("--batch-segments", type=int, nargs="+", default=list(BATCH_SEGMENTS))
    parser.add_argument("--nsim", type=int, nargs="+", default=list(BATCH_NSIM))
    parser.add_argument("--threads", type=int, default=None, help="MuJoCo threads (all)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    sections = {"single": single_rows, "batch": batch_rows, "modal_batch": modal_batch_rows}
    with threadpool_limits(1):
        for name in args.sections:
            for row in sections[name](args):
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
