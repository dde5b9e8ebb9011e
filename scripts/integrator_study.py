"""Integrator and segment-count study for the MuJoCo spacecraft (models/README.md).

For each integrator and timestep (fractions of the integrator's stability limit) at the
default segment count, and for each segment count at the default integrator:

* free vibration from a first-mode deflection (tip 1 cm), no torque, 10 s: relative
  energy drift max|E - E0|/E0, angular momentum error, and the hub-angle error against
  the exact linear solution of the same model (``q0 cos(omega_1 t)``), i.e. the
  integration error alone;
* a 15 deg rest-to-rest bang-bang slew (eq 10) plus 5 s of coasting, the torque held
  over 1 ms control periods (the closed loop's rate), the physics taking ``m`` steps per
  period: max hub-angle difference and final elastic energy against the modal reference
  model (7 modes, exact zero-order hold per period), and against the same MuJoCo model
  integrated by RK4 at 1/64 of the period (the integration error alone);
* cost: wall-clock seconds per simulated second of ``mj_step`` (C loop, no Python).

Usage: ``python scripts/integrator_study.py [--quick] [--tip-mass KG] [--json]`` (about
5 minutes per spacecraft on one core; ``--from-json FILE`` formats a saved result as the
markdown tables of models/README.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time

import mujoco
import numpy as np

from spaceslew.io.table import format_table
from spaceslew.models import mjcf
from spaceslew.models.linearize import antisymmetric_modes, highest_frequency, mode_qpos
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.models.timestep import STABILITY_LIMIT, TIMESTEP_SAFETY
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant

SLEW_ANGLE = math.radians(15.0)  # rad, the paper's Fig 3 manoeuvre
COAST = 5.0  # s after the slew
FREE_DURATION = 10.0  # s
TIP = 0.01  # m, initial first-mode tip deflection
PERIOD = 1e-3  # s, control period of the slew (1 kHz, as the closed loop)
#: The springs this study measured (models/README.md, "Convergence table", "Integrator
#: and timestep"): the single factor, at N = 20; the per-hinge
#: springs and the default N are scripts/segment_study.py's.
UNIFORM = "single-factor"
STUDY_N_SEGMENTS = 20


def _physics(
    params: SpacecraftParams, n: int, integrator: str, dt: float, calibration: str = UNIFORM
) -> SpacecraftPhysics:
    model = mjcf.spacecraft_model(params, n, calibration=calibration)
    model.opt.timestep = dt  # the study also runs beyond the accepted range
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    return SpacecraftPhysics.from_mj_model(model)


def free_vibration(params: SpacecraftParams, n: int, integrator: str, dt: float) -> dict:
    physics = _physics(params, n, integrator, dt)
    model = physics.model.ptr
    omega, _ = antisymmetric_modes(model, params.n_appendages, n)
    q0 = mode_qpos(model, params.n_appendages, n, 1, TIP)
    with physics.reset_context():
        physics.data.qpos[:] = q0
    e0 = physics.total_energy()
    steps = round(FREE_DURATION / dt)
    stride = max(1, steps // 2000)
    drift = momentum = angle = 0.0
    for k in range(0, steps, stride):
        physics.step(min(stride, steps - k))
        t = physics.time()
        drift = max(drift, abs(physics.total_energy() - e0) / e0)
        momentum = max(momentum, abs(physics.total_angular_momentum()))
        angle = max(angle, abs(physics.hub_angle() - q0[0] * math.cos(omega[1] * t)))
    return {"energy_drift": drift, "momentum_error": momentum, "hub_error": angle / abs(q0[0])}


def _bang_bang(params: SpacecraftParams) -> tuple[float, float]:
    """(N*m, s): torque level and the rest-to-rest time of eq (10)."""
    u0 = params.max_torque
    return u0, 2.0 * math.sqrt(params.total_inertia * SLEW_ANGLE / u0)


def _torque(t: float, u0: float, tf: float) -> float:
    return u0 if t < tf / 2 else (-u0 if t < tf else 0.0)


def slew_mujoco(
    params: SpacecraftParams,
    n: int,
    integrator: str,
    substeps: int,
    calibration: str = UNIFORM,
    period: float = PERIOD,
) -> np.ndarray:
    """(t, hub angle, elastic energy) per control period; ``substeps`` physics steps each."""
    physics = _physics(params, n, integrator, period / substeps, calibration)
    u0, tf = _bang_bang(params)
    rows = []
    for k in range(round((tf + COAST) / period)):
        physics.set_control([_torque(k * period, u0, tf)])
        physics.step(substeps)
        rows.append((physics.time(), physics.hub_angle(), physics.elastic_energy()))
    return np.array(rows)


def slew_modal(params: SpacecraftParams) -> np.ndarray:
    plant = ModalPlant(build_modal_model(params), PERIOD, method="zoh")
    u0, tf = _bang_bang(params)
    rows = []
    for k in range(round((tf + COAST) / PERIOD)):
        plant.step(_torque(k * PERIOD, u0, tf))
        rows.append((plant.time, plant.hub_angle, plant.elastic_energy))
    return np.array(rows)


def cost_per_second(params: SpacecraftParams, n: int, integrator: str, dt: float) -> float:
    """Wall-clock s per simulated s of mj_step (nstep loop in C), best of 3."""
    physics = _physics(params, n, integrator, dt)
    model, data = physics.model.ptr, physics.data.ptr
    data.qpos[:] = mode_qpos(model, params.n_appendages, n, 1, TIP)
    steps = max(500, round(1.0 / dt))
    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        mujoco.mj_step(model, data, steps)
        best = min(best, time.perf_counter() - start)
    return best / (steps * dt)


def slew_errors(mj: np.ndarray, reference: np.ndarray) -> dict:
    """Max hub-angle difference (deg) at the control instants, final elastic energies."""
    return {
        "hub_diff_deg": math.degrees(float(np.max(np.abs(mj[:, 1] - reference[:, 1])))),
        "final_elastic_J": float(mj[-1, 2]),
        "ref_final_elastic_J": float(reference[-1, 2]),
    }


def _substeps(fraction: float, integrator: str, omega_max: float) -> int:
    """Physics steps per period so that dt <= fraction x the stability limit."""
    return max(1, math.ceil(PERIOD * omega_max / (fraction * STABILITY_LIMIT[integrator])))


def integrator_rows(params: SpacecraftParams, n: int, fractions: list[float]) -> list[dict]:
    omega_max = highest_frequency(mjcf.spacecraft_model(params, n))
    fine = slew_mujoco(params, n, "RK4", 64)
    modal = slew_modal(params)
    rows = []
    for integrator in ("RK4", "implicitfast", "Euler"):
        for fraction in fractions:
            substeps = _substeps(fraction, integrator, omega_max)
            dt = PERIOD / substeps
            mj = slew_mujoco(params, n, integrator, substeps)
            row = {"integrator": integrator, "substeps": substeps, "dt": dt}
            row["dt_over_limit"] = dt * omega_max / STABILITY_LIMIT[integrator]
            row.update(free_vibration(params, n, integrator, dt))
            row.update({f"modal_{k}": v for k, v in slew_errors(mj, modal).items()})
            row["self_hub_diff_deg"] = slew_errors(mj, fine)["hub_diff_deg"]
            row["cost_s_per_s"] = cost_per_second(params, n, integrator, dt)
            rows.append(row)
    return rows


def near_limit_rows(params: SpacecraftParams, n: int, fractions: list[float]) -> list[dict]:
    """RK4 at ``fractions`` of its limit exactly: free vibration, and the slew with the
    torque held over two steps against 128 steps per hold (integration error alone)."""
    omega_max = highest_frequency(mjcf.spacecraft_model(params, n))
    rows = []
    for fraction in fractions:
        dt = fraction * STABILITY_LIMIT["RK4"] / omega_max
        row = {"fraction": fraction, "dt": dt}
        row.update(free_vibration(params, n, "RK4", dt))
        coarse = slew_mujoco(params, n, "RK4", 2, period=2 * dt)
        fine = slew_mujoco(params, n, "RK4", 128, period=2 * dt)
        row["self_hub_diff_deg"] = slew_errors(coarse, fine)["hub_diff_deg"]
        rows.append(row)
    return rows


def segment_rows(params: SpacecraftParams, counts: list[int], integrator: str) -> list[dict]:
    """Frequency errors (calibrated and k = EI/h) and slew accuracy per segment count, at
    the default timestep rule (TIMESTEP_SAFETY of the limit, whole steps per period)."""
    modal = slew_modal(params)
    reference = build_modal_model(params).frequencies_hz
    rows = []
    for n in counts:
        row: dict = {"n_segments": n}
        for calibration, tag in ((UNIFORM, "cal"), ("none", "raw")):
            model = mjcf.spacecraft_model(params, n, calibration=calibration)
            omega, _ = antisymmetric_modes(model, params.n_appendages, n)
            errors = omega[1:4] / (2 * math.pi) / reference[1:4] - 1.0
            row.update({f"f{i + 1}_{tag}": float(e) for i, e in enumerate(errors)})
            substeps = _substeps(TIMESTEP_SAFETY, integrator, highest_frequency(model))
            mj = slew_mujoco(params, n, integrator, substeps, calibration)
            row[f"hub_diff_deg_{tag}"] = slew_errors(mj, modal)["hub_diff_deg"]
            row[f"final_elastic_J_{tag}"] = float(mj[-1, 2])
        row["ref_final_elastic_J"] = float(modal[-1, 2])
        row["dt"] = PERIOD / substeps
        row["cost_s_per_s"] = cost_per_second(params, n, integrator, PERIOD / substeps)
        rows.append(row)
    return rows


def markdown(rows: list[dict]) -> str:
    """A markdown table of ``rows`` (floats to 3 significant digits)."""
    keys = list(rows[0])
    cells = [
        [f"{row[k]:.3g}" if isinstance(row[k], float) else str(row[k]) for k in keys]
        for row in rows
    ]
    return format_table(keys, cells, markdown=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 10, fewer cases")
    parser.add_argument("--tip-mass", type=float, default=0.0, help="kg, at each tip")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--from-json", help="format a saved --json result instead of running")
    args = parser.parse_args()
    if args.from_json:
        with open(args.from_json, encoding="utf-8") as handle:
            result = json.load(handle)
    else:
        params = dataclasses.replace(DEFAULT_SPACECRAFT, tip_mass=args.tip_mass)
        n = 10 if args.quick else STUDY_N_SEGMENTS
        fractions = [0.5] if args.quick else [0.05, 0.25, 0.5, 0.9]
        counts = [5, 10] if args.quick else [5, 10, 16, 20, 30, 40]
        result = {
            "n_segments": n,
            "tip_mass": args.tip_mass,
            "integrators": integrator_rows(params, n, fractions),
            "rk4_near_limit": near_limit_rows(params, n, [0.75, 0.89]),
            "segments": segment_rows(params, counts, "RK4"),
        }
    if args.json:
        print(json.dumps(result, indent=1))
        return
    print(f"Integrators at N = {result['n_segments']}:\n\n{markdown(result['integrators'])}\n")
    if "rk4_near_limit" in result:
        print(f"RK4 near its limit:\n\n{markdown(result['rk4_near_limit'])}\n")
    print(f"Segment counts (RK4, default timestep rule):\n\n{markdown(result['segments'])}")


if __name__ == "__main__":
    main()
