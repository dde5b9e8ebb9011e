"""How well the first bang identifies the flown spacecraft: errors against the truth.

Each run flies the first bang of a rest-to-rest slew open loop, a constant torque
``TORQUE_FRACTION u0`` of the design (the adaptive law's first bang), on the modal plant
(:class:`~spaceslew.sim.batch_modal.BatchModalPlant`, the 7-mode, 120-element reference
model of its own, dispersed, spacecraft, with modal damping ``zeta``) through the sensors
as flown; at ``window`` s the attitude samples that have arrived by then (each dated when
it was taken) and the torque are handed to :func:`spaceslew.control.identify.identify`.
The identified total inertia and first-mode frequency are compared with the truth's
(:func:`identification_errors`); :func:`corner_table` does so on the 8 corners of the
robustness box (:data:`~spaceslew.studies.robustness.DISPERSION`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.control.identify import Identification, identify
from spaceslew.errors import ParameterError
from spaceslew.params import Hardware, SensorParams, SpacecraftParams, StructureParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.sensors import IDEAL_SENSORS, sample_steps
from spaceslew.studies.robustness import DISPERSION, dispersed

__all__ = [
    "FirstBang",
    "TORQUE_FRACTION",
    "corner_plants",
    "corner_table",
    "fly_first_bang",
    "format_corner_table",
    "format_plant_table",
    "fly_scenario",
    "plant_table",
    "format_identifiability",
    "identifiability",
    "identification_errors",
]

#: The first bang's torque, as a fraction of the design u0 (the adaptive law's).
TORQUE_FRACTION = 0.97
#: The study's slew, damping, windows and noise seeds.
SLEW_DEG = 15.0
DAMPING_RATIO = 0.005
WINDOWS_S = (0.9, 0.5)
SEEDS = 20


@dataclass(frozen=True)
class FirstBang:
    """What a flight of the first bang gives :func:`identify`: ``t`` s ``(m,)``, ``angle``
    rad ``(m, nsim)``, ``torque`` N*m ``(m_steps, nsim)``, ``angle_sigma`` rad ``(nsim,)``."""

    t: np.ndarray
    angle: np.ndarray
    torque: np.ndarray
    angle_sigma: np.ndarray

    def identify(
        self, design: SpacecraftParams, control_dt: float, **kwargs: Any
    ) -> Identification:
        """:func:`~spaceslew.control.identify.identify` on these samples."""
        return identify(
            design, self.t, self.angle, self.torque, control_dt, self.angle_sigma, **kwargs
        )


def fly_first_bang(
    design: SpacecraftParams,
    truth: Sequence[SpacecraftParams],
    window: float,
    sensors: SensorParams | Sequence[SensorParams] = IDEAL_SENSORS,
    damping_ratio: float = DAMPING_RATIO,
    slew_deg: float = SLEW_DEG,
    control_dt: float = DEFAULT_CONTROL_DT,
    torque: np.ndarray | None = None,
    structure: StructureParams | Sequence[StructureParams] | None = None,
) -> FirstBang:
    """Fly ``truth``'s runs for ``window`` s at ``TORQUE_FRACTION`` of ``design``'s u0 (or
    the ``torque`` profile, N*m per control step, ``(window / control_dt,)``) and keep
    the attitude samples that have arrived by then (module docstring). ``structure``
    (one, or one per run) replaces the modal damping ``damping_ratio`` of every mode."""
    nsim = len(truth)
    per_run = [sensors] * nsim if isinstance(sensors, SensorParams) else list(sensors)
    spec = per_run[0]
    period = sample_steps(spec, control_dt)
    plant = BatchModalPlant(
        truth,
        np.full(nsim, -math.radians(slew_deg)),
        np.zeros(nsim),
        control_dt,
        structure=structure or StructureParams(damping_ratio=(damping_ratio,)),
        sensors=per_run,
    )
    n_steps = int(round(window / control_dt))
    profile = np.full(n_steps, TORQUE_FRACTION * design.max_torque) if torque is None else torque
    if np.shape(profile) != (n_steps,):
        raise ParameterError(f"torque must have shape ({n_steps},), got {np.shape(profile)}")
    torque = np.repeat(np.asarray(profile, dtype=float)[:, None], nsim, axis=1)
    seen = [plant.reset()[0]]
    for k in range(n_steps):
        seen.append(plant.step(torque[k])[0])
    delay = spec.delay_samples * period  # control steps from a sample to its use
    used = np.arange(delay, n_steps + 1, period)  # the steps at which a new sample arrives
    t = (used - delay) * control_dt
    sigma = np.array([s.attitude_noise for s in per_run])
    return FirstBang(t, np.array(seen)[used], torque, sigma)


def identification_errors(
    result: Identification, truth: Sequence[SpacecraftParams], damping_ratio: float
) -> dict[str, np.ndarray]:
    """Per run, each identified value minus the truth's and its z-score (error over the
    stated standard error; NaN for a held value): ``{name: error}``, ``{name + "_z": z}``
    and ``{name + "_true": truth}`` for the fitted parameters, the total inertia and the
    first frequency (Hz)."""
    true_values = {
        "hub_inertia": [p.hub_inertia for p in truth],
        "flexural_rigidity": [p.flexural_rigidity for p in truth],
        "linear_density": [p.linear_density for p in truth],
        "damping_ratio": [damping_ratio] * len(truth),
        "total_inertia": [p.total_inertia for p in truth],
        "first_frequency": [first_frequency_hz(p) for p in truth],
    }
    out = {}
    for name, values in true_values.items():
        error = np.atleast_1d(getattr(result, name)) - np.array(values)
        out[name] = error
        se = np.atleast_1d(getattr(result.std_error, name))
        out[name + "_z"] = np.where(se > 0.0, error / np.where(se > 0.0, se, 1.0), np.nan)
        out[name + "_true"] = np.array(values)
    return out


def first_frequency_hz(spacecraft: SpacecraftParams) -> float:
    """Hz, the first flexible mode of the reference model (120 elements)."""
    return float(build_modal_model(spacecraft, n_modes=2).frequencies_hz[1])


def corner_plants(
    nominal: SpacecraftParams, dispersion: Mapping[str, float] = DISPERSION
) -> list[tuple[dict[str, float], SpacecraftParams]]:
    """The 2^n corners of the box: ``(factors, spacecraft)``."""
    corners = itertools.product(*[(1.0 - d, 1.0 + d) for d in dispersion.values()])
    out = []
    for combo in corners:
        factors = dict(zip(dispersion, combo, strict=True))
        out.append((factors, dispersed(nominal, factors)))
    return out


def corner_table(
    design: SpacecraftParams,
    reference: SensorParams,
    windows: Sequence[float] = WINDOWS_S,
    seeds: int = SEEDS,
    damping_ratio: float = DAMPING_RATIO,
    control_dt: float = DEFAULT_CONTROL_DT,
) -> list[dict[str, Any]]:
    """One row per corner and window: the relative errors (%) of the total inertia and
    the first frequency with ideal sensors, and with ``reference`` over ``seeds`` noise
    seeds (mean, RMS, the mean stated standard error, RMS z, runs accepted; corner ``c``
    has the seeds ``c seeds .. (c + 1) seeds - 1``)."""
    corners = corner_plants(design)
    truth = [plant for _, plant in corners]
    rows = []
    for window in windows:
        ideal = fly_first_bang(
            design, truth, window, IDEAL_SENSORS, damping_ratio, control_dt=control_dt
        )
        ideal_fit = ideal.identify(design, control_dt)
        ideal_err = identification_errors(ideal_fit, truth, damping_ratio)
        noisy_truth = [plant for plant in truth for _ in range(seeds)]
        noisy_sensors = [
            replace(reference, seed=c * seeds + s) for c in range(len(truth)) for s in range(seeds)
        ]
        noisy = fly_first_bang(
            design, noisy_truth, window, noisy_sensors, damping_ratio, control_dt=control_dt
        )
        noisy_fit = noisy.identify(design, control_dt)
        noisy_err = identification_errors(noisy_fit, noisy_truth, damping_ratio)
        for i, (factors, _) in enumerate(corners):
            block = slice(i * seeds, (i + 1) * seeds)
            row: dict[str, Any] = {"window_s": window, **factors}
            row["ideal_accepted"] = bool(np.atleast_1d(ideal_fit.accepted)[i])
            for name in ("total_inertia", "first_frequency"):
                true_value = ideal_err[name + "_true"][i]
                row[f"ideal_{name}_err_pct"] = 100.0 * ideal_err[name][i] / true_value
                err = 100.0 * noisy_err[name][block] / true_value
                se = 100.0 * np.atleast_1d(getattr(noisy_fit.std_error, name))[block] / true_value
                row[f"noisy_{name}_mean_pct"] = float(np.mean(err))
                row[f"noisy_{name}_rms_pct"] = float(np.sqrt(np.mean(err**2)))
                row[f"noisy_{name}_se_pct"] = float(np.mean(se))
                row[f"noisy_{name}_rms_z"] = float(
                    np.sqrt(np.mean(noisy_err[name + "_z"][block] ** 2))
                )
            row["noisy_accepted"] = int(np.sum(np.atleast_1d(noisy_fit.accepted)[block]))
            row["seeds"] = seeds
            rows.append(row)
    return rows


def identifiability(
    design: SpacecraftParams,
    reference: SensorParams,
    window: float,
    seeds: int = 200,
    damping_ratio: float = DAMPING_RATIO,
    control_dt: float = DEFAULT_CONTROL_DT,
    hold_damping: bool = False,
) -> dict[str, Any]:
    """What ``seeds`` noise realisations of ``design`` itself say of each fitted value:
    the mean stated standard error and the errors' own spread (both relative to the
    truth, %; the damping ratio's absolute), the mean and RMS z-score, and the mean
    correlation matrix of the five fitted parameters. ``hold_damping``: the damping ratio
    is held at the truth's instead of fitted."""
    truth = [design] * seeds
    sensors = [replace(reference, seed=s) for s in range(seeds)]
    flight = fly_first_bang(design, truth, window, sensors, damping_ratio, control_dt=control_dt)
    held = damping_ratio if hold_damping else None
    result = flight.identify(design, control_dt, damping_ratio=held)
    errors = identification_errors(result, truth, damping_ratio)
    rows = {}
    for name in (
        "hub_inertia",
        "flexural_rigidity",
        "linear_density",
        "damping_ratio",
        "total_inertia",
        "first_frequency",
    ):
        scale = 1.0 if name == "damping_ratio" else 100.0 / errors[name + "_true"][0]
        z = errors[name + "_z"]
        rows[name] = {
            "stated_se": float(scale * np.mean(getattr(result.std_error, name))),
            "error_std": float(scale * np.std(errors[name])),
            "mean_z": float(np.mean(z)),
            "rms_z": float(np.sqrt(np.mean(z**2))),
        }
    return {
        "window_s": window,
        "held_damping": held,
        "seeds": seeds,
        "accepted": int(np.sum(result.accepted)),
        "rows": rows,
        "correlation": np.mean(result.correlation, axis=0).tolist(),
    }


def format_identifiability(study: dict[str, Any]) -> str:
    """A markdown table of :func:`identifiability`."""
    held = study["held_damping"]
    damping = "damping fitted" if held is None else f"damping held at {held}"
    lines = [
        f"window {study['window_s']} s, {damping}, {study['seeds']} seeds, "
        f"{study['accepted']} accepted",
        "",
        "| value | stated std error | spread of the errors | mean z | RMS z |",
        "|---|---|---|---|---|",
    ]
    for name, row in study["rows"].items():
        unit = "" if name == "damping_ratio" else " %"
        if held is not None and name == "damping_ratio":
            continue
        lines.append(
            f"| {name} | {row['stated_se']:.3g}{unit} | {row['error_std']:.3g}{unit} | "
            f"{row['mean_z']:+.2f} | {row['rms_z']:.2f} |"
        )
    short = ("I_h", "EI", "rho", "zeta", "theta_0")
    lines += ["", "| correlation | " + " | ".join(short) + " |", "|---" * 6 + "|"]
    for label, row in zip(short, study["correlation"], strict=True):
        lines.append(f"| {label} | " + " | ".join(f"{c:+.3f}" for c in row) + " |")
    return "\n".join(lines)


def format_corner_table(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of :func:`corner_table` (errors in % of the truth)."""
    head = (
        "| window s | EI | I_h | rho | ideal dI/I % | ideal df1/f1 % | ref dI/I mean (RMS) % "
        "| ref std err I % | ref df1/f1 mean (RMS) % | ref std err f1 % | ref RMS z I, f1 "
        "| accepted |"
    )
    lines = [head, "|---" * 12 + "|"]
    for r in rows:
        lines.append(
            f"| {r['window_s']} | {r['flexural_rigidity']:.1f} | {r['hub_inertia']:.1f} "
            f"| {r['linear_density']:.1f} | {r['ideal_total_inertia_err_pct']:+.5f} "
            f"| {r['ideal_first_frequency_err_pct']:+.5f} "
            f"| {r['noisy_total_inertia_mean_pct']:+.3f} ({r['noisy_total_inertia_rms_pct']:.3f}) "
            f"| {r['noisy_total_inertia_se_pct']:.3f} "
            f"| {r['noisy_first_frequency_mean_pct']:+.3f} "
            f"({r['noisy_first_frequency_rms_pct']:.3f}) "
            f"| {r['noisy_first_frequency_se_pct']:.3f} "
            f"| {r['noisy_total_inertia_rms_z']:.2f}, {r['noisy_first_frequency_rms_z']:.2f} "
            f"| {int(r['ideal_accepted'])}/1, {r['noisy_accepted']}/{r['seeds']} |"
        )
    return "\n".join(lines)


#: The damping form of each plant's structure (``identify``'s ``damping_exponent``): the
#: modal plants damp every mode at the ratio given, the MuJoCo chain in proportion to
#: stiffness (docs/hardware-damping.md).
PLANT_DAMPING_EXPONENT = {"modal": 0.0, "modal-rotating": 0.0, "mujoco": 1.0}


def fly_scenario(
    design: SpacecraftParams,
    truth: SpacecraftParams,
    plant: str,
    window: float,
    sensors: SensorParams,
    damping_ratio: float = DAMPING_RATIO,
    slew_deg: float = SLEW_DEG,
    control_dt: float = DEFAULT_CONTROL_DT,
) -> FirstBang:
    """One run's first bang on any plant through :func:`spaceslew.sim.simulate.run`: the
    rigid bang-bang law of a design whose u0 is ``TORQUE_FRACTION`` of ``design``'s (so a
    constant ``TORQUE_FRACTION u0`` over a window shorter than half its slew), open loop.
    The gyro is flown noise-free: the fit reads only the attitude, and the rest-to-rest
    law would refuse a start on a noisy gyro's first sample."""
    from spaceslew.sim.scenario import Scenario  # deferred: the plants import MuJoCo
    from spaceslew.sim.simulate import run

    quiet_gyro = replace(sensors, gyro_angle_random_walk=0.0, gyro_bias_instability=0.0)
    structure = StructureParams(damping_ratio=(damping_ratio,))
    hardware = Hardware(structure=structure, sensors=quiet_gyro)
    scenario = Scenario(
        spacecraft=truth,
        design=replace(design, max_torque=TORQUE_FRACTION * design.max_torque),
        plant=plant,
        law="time-optimal",
        settings={"n_modes": 0},
        initial_error=-math.radians(slew_deg),
        duration=window,
        control_dt=control_dt,
        hardware=hardware,
    )
    series = run(scenario).series
    n_steps = len(series["t"]) - 1
    torque = series["torque"][:n_steps, None]
    if not np.allclose(torque, torque[0], rtol=1e-12, atol=0.0):
        raise ParameterError(f"the window {window!r} s is longer than the first bang")
    period = sample_steps(sensors, control_dt)
    delay = sensors.delay_samples * period
    used = np.arange(delay, n_steps + 1, period)
    t = (used - delay) * control_dt
    angle = series["measured_angle"][used, None]
    return FirstBang(t, angle, torque, np.array([sensors.attitude_noise]))


def plant_table(
    design: SpacecraftParams,
    reference: SensorParams,
    plants: Sequence[str] = ("mujoco", "modal-rotating"),
    window: float = WINDOWS_S[0],
    seeds: int = 3,
    damping_ratio: float = DAMPING_RATIO,
) -> list[dict[str, Any]]:
    """Per plant and corner of the box: the relative errors (%) of the identified total
    inertia and first frequency against the truth's (the continuum's, which the MuJoCo
    chain is calibrated to), with exact samples and with ``reference`` over ``seeds``
    seeds (RMS and RMS z), the plant's damping form stated
    (:data:`PLANT_DAMPING_EXPONENT`)."""
    rows = []
    for plant in plants:
        exponent = PLANT_DAMPING_EXPONENT[plant]
        for c, (factors, truth) in enumerate(corner_plants(design)):
            row: dict[str, Any] = {"plant": plant, **factors}
            fits = {}
            for label, sensors in [("ideal", IDEAL_SENSORS)] + [
                (f"ref{s}", replace(reference, seed=c * seeds + s)) for s in range(seeds)
            ]:
                flight = fly_scenario(design, truth, plant, window, sensors, damping_ratio)
                fits[label] = flight.identify(
                    design, DEFAULT_CONTROL_DT, damping_exponent=exponent
                )
            for name in ("total_inertia", "first_frequency"):
                true_value = (
                    truth.total_inertia if name == "total_inertia" else first_frequency_hz(truth)
                )
                err = {
                    k: 100.0 * (_one(getattr(f, name)) - true_value) / true_value
                    for k, f in fits.items()
                }
                z = [
                    (_one(getattr(f, name)) - true_value) / _one(getattr(f.std_error, name))
                    for k, f in fits.items()
                    if k != "ideal"
                ]
                noisy = [v for k, v in err.items() if k != "ideal"]
                row[f"ideal_{name}_err_pct"] = err["ideal"]
                row[f"ref_{name}_rms_pct"] = float(np.sqrt(np.mean(np.square(noisy))))
                row[f"ref_{name}_rms_z"] = float(np.sqrt(np.mean(np.square(z))))
            row["accepted"] = sum(bool(_one(f.accepted)) for f in fits.values())
            row["runs"] = len(fits)
            row["ideal_reason"] = fits["ideal"].reason[0]
            rows.append(row)
    return rows


def _one(value: Any) -> float:
    """The one value of a batch of one run."""
    return float(np.asarray(value).reshape(-1)[0])


def format_plant_table(rows: Sequence[dict[str, Any]]) -> str:
    """A markdown table of :func:`plant_table`."""
    lines = [
        "| plant | EI | I_h | rho | ideal dI/I % | ideal df1/f1 % | ref dI/I RMS % "
        "| ref df1/f1 RMS % | ref RMS z I, f1 | accepted |",
        "|---" * 10 + "|",
    ]
    for r in rows:
        lines.append(
            f"| {r['plant']} | {r['flexural_rigidity']:.1f} | {r['hub_inertia']:.1f} "
            f"| {r['linear_density']:.1f} | {r['ideal_total_inertia_err_pct']:+.4f} "
            f"| {r['ideal_first_frequency_err_pct']:+.4f} "
            f"| {r['ref_total_inertia_rms_pct']:.3f} | {r['ref_first_frequency_rms_pct']:.3f} "
            f"| {r['ref_total_inertia_rms_z']:.2f}, {r['ref_first_frequency_rms_z']:.2f} "
            f"| {r['accepted']}/{r['runs']} |"
        )
    return "\n".join(lines)
