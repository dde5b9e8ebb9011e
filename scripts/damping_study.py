"""Structural damping in both plants: free decay of mode 1, chain modal damping, validate.

    PYTHONPATH=$PWD python scripts/damping_study.py [--zeta 0.005 [0.01 ...]]
        [--segments 4 6 14] [--validate] [--decay-s 40]

1. Free decay: mode 1 alone excited (modal: ``eta_1``; MuJoCo: the chain's linearised
   mode-1 shape, 1 mm at the tip), no torque, ``--decay-s`` seconds; the tip deflection's
   peaks (parabolic interpolation of the 1 ms samples) give the decay rate by a log-linear
   fit and the envelope's largest deviation from ``e^(-zeta omega t)``.
2. The MuJoCo chain's antisymmetric modal damping ratios, modes 1-6, from its damped
   eigenvalues, over each mode's target ``zeta_i`` (``--zeta``: a list for modes 1, 2,
   ..., the last value holding for the rest).
3. ``--validate``: ``spaceslew validate``'s cases and thresholds with ``[structure]
   damping_ratio = zeta`` on every plant (MuJoCo at the default segment count).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from spaceslew.models.damping import chain_damping_ratios
from spaceslew.models.linearize import antisymmetric_modes, mode_qpos
from spaceslew.models.physics import SpacecraftPhysics
from spaceslew.params import DEFAULT_SPACECRAFT, Hardware, StructureParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.reference.modal_plant import ModalPlant
from spaceslew.studies.validate import format_report, validate

SAMPLE_S = 1e-3  # s, the sampling of the tip deflection


def peaks(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(times s, amplitudes) of the local maxima of |x|, parabolically interpolated."""
    y = np.abs(x)
    i = np.flatnonzero((y[1:-1] >= y[:-2]) & (y[1:-1] > y[2:])) + 1
    y0, y1, y2 = y[i - 1], y[i], y[i + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2)
    return t[i] + shift * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * shift


def decay_fit(t: np.ndarray, x: np.ndarray, zeta: float, omega: float) -> tuple[float, float]:
    """(fitted decay rate / (zeta omega) - 1, largest |envelope / e^(-zeta omega t) - 1|)."""
    times, amplitudes = peaks(t, x)
    rate = -np.polyfit(times, np.log(amplitudes), 1)[0]
    envelope = amplitudes / (amplitudes[0] * np.exp(-zeta * omega * (times - times[0])))
    return float(rate / (zeta * omega) - 1.0), float(np.max(np.abs(envelope - 1.0)))


def modal_decay(structure: StructureParams, duration_s: float, method: str) -> tuple:
    model = build_modal_model(DEFAULT_SPACECRAFT)
    plant = ModalPlant(model, SAMPLE_S, method, structure)
    n = round(duration_s / SAMPLE_S)
    tip = np.empty(n)
    plant.reset()
    eta = np.zeros(model.n_modes)
    eta[1] = 1e-2  # kg^0.5*m: mode 1 alone
    plant._zu[: model.n_modes] = eta  # noqa: SLF001 (a free-decay initial condition)
    for k in range(n):
        tip[k] = plant.tip_deflection
        plant.step(0.0)
    return decay_fit(np.arange(n) * SAMPLE_S, tip, structure.ratio(1), float(model.omega[1]))


def mujoco_decay(structure: StructureParams, n_segments: int, duration_s: float) -> tuple:
    params = DEFAULT_SPACECRAFT
    physics = SpacecraftPhysics.for_control_period(
        params, SAMPLE_S, n_segments, structure=structure
    )
    model = physics.model.ptr
    omega = float(antisymmetric_modes(model, params.n_appendages, n_segments)[0][1])
    physics.data.qpos[:] = mode_qpos(model, params.n_appendages, n_segments, 1, 1e-3)
    physics.data.qvel[:] = 0.0
    physics.forward()
    steps = round(SAMPLE_S / model.opt.timestep)
    n = round(duration_s / SAMPLE_S)
    tip = np.empty(n)
    for k in range(n):
        tip[k] = physics.tip_deflections()[0]
        for _ in range(steps):
            physics.step()
    fit = decay_fit(np.arange(n) * SAMPLE_S, tip, structure.ratio(1), omega)
    return (*fit, float(model.opt.timestep))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--zeta", type=float, nargs="+", default=[0.005])
    parser.add_argument("--segments", type=int, nargs="+", default=[4, 6, 14])
    parser.add_argument("--decay-s", type=float, default=40.0)
    parser.add_argument("--validate", action="store_true")
    args = parser.parse_args()
    structure = StructureParams(damping_ratio=tuple(args.zeta))
    omega_1 = float(build_modal_model(DEFAULT_SPACECRAFT).omega[1])
    print(
        f"zeta = {structure.damping_ratio}, omega_1 = {omega_1:.6f} rad/s, "
        f"{args.decay_s} s of free decay"
    )
    print(f"  ({args.decay_s * omega_1 / (2 * math.pi):.1f} periods)")
    for method in ("zoh", "rk4"):
        rate, envelope = modal_decay(structure, args.decay_s, method)
        print(f"modal {method}: decay rate {rate:+.2e} rel., envelope within {envelope:.2e}")
    for n in args.segments:
        start = time.perf_counter()
        rate, envelope, dt = mujoco_decay(structure, n, args.decay_s)
        physics = SpacecraftPhysics.for_control_period(
            DEFAULT_SPACECRAFT, SAMPLE_S, n, structure=structure
        )
        modes = min(6, n)
        targets = np.array([structure.ratio(i) for i in range(1, modes + 1)])
        ratios = chain_damping_ratios(physics.model.ptr, 4, n, modes) / targets
        print(
            f"MuJoCo N={n} (dt {dt:.3g} s): decay rate {rate:+.2e} rel., envelope within "
            f"{envelope:.2e}; zeta_i/target modes 1-{ratios.size}: {np.round(ratios, 3)} "
            f"({time.perf_counter() - start:.1f} s wall)"
        )
    if args.validate:
        # validate() flies its ``hardware`` on every case (a case's own is replaced).
        hardware = Hardware(structure=structure)
        print(format_report(validate(hardware=hardware, progress=print)))


if __name__ == "__main__":
    main()
