"""How consistent the hub estimator is, and how much noise it removes, on the design plant.

:func:`consistency` flies ``seeds`` runs of the design spacecraft on the modal plant
(:class:`~spaceslew.sim.batch_modal.BatchModalPlant`, its default 7 modes: 3 more than
the estimator's, which it does not know) under the open-loop 3-mode time-optimal
rest-to-rest profile (every mode excited, the same torque in every run), each run with
its own seed of the same sensors, and runs one batched
:class:`~spaceslew.control.estimator.HubEstimator` (the laws' own,
:func:`~spaceslew.control.design_estimator.design_estimator`) on what the sensors show. At every
gyro sample instant it takes the normalised estimation error squared of the hub's (angle,
rate) estimate against the true hub motion of the modes the filter carries (the rigid mode
and modes 1-3: the truncated modes' own ringing, about 2e-4 rad/s here, is outside its
state by design), ``NEES = e^T P^-1 e`` (``P`` the filter's covariance of that estimate): for
a consistent filter each is chi-square with 2 degrees of freedom, and their mean over
``seeds`` runs lies in ``[chi2(0.025, 2 s), chi2(0.975, 2 s)] / s`` at 95 %
(Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking and
Navigation*, 2001, sec. 5.4.2). It also reports the RMS of the hub-rate error of the
estimate (against the true hub, and against the modes it carries) and of the raw (held,
delayed) gyro, over the whole run and over the rest after the manoeuvre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from spaceslew.control.base import Measurement, Target
from spaceslew.control.design_estimator import design_estimator
from spaceslew.control.estimator import DEFAULT_MODEL_ERROR
from spaceslew.control.registry import build_controller
from spaceslew.params import DEFAULT_SPACECRAFT, SensorParams, SpacecraftParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.studies.tolerance import REFERENCE_SENSORS

__all__ = ["DESIGN_SENSORS", "Consistency", "consistency", "fly"]

#: The reference sensors with one sample of delay (100 Hz, 5 arcsec, 0.15 deg/h^0.5 ARW,
#: 1 deg/h bias instability).
DESIGN_SENSORS = replace(REFERENCE_SENSORS, delay_samples=1)
#: The flexible modes the flown profile cancels: 3, so that the modes the filter leaves out
#: (4 and up) ring; ``adaptive-time-optimal``'s plan cancels 6.
PROFILE_MODES = 3
#: rad, the slew (15 deg, as the paper's).
SLEW_RAD = math.radians(15.0)


@dataclass(frozen=True)
class Consistency:
    """What :func:`consistency` measured.

    Attributes:
        t: s, the sample instants checked, (k,).
        mean_nees: the mean NEES over the runs at each, (k,).
        band: the 95 % band of that mean (chi-square, 2 x runs degrees of freedom).
        rate_rms: rad/s, the RMS hub-rate error of the estimate and of the raw gyro,
            over the whole run and over the rest after the manoeuvre (``estimate_*``,
            ``gyro_*``), and of the estimate against the modes it carries (``modelled_*``).
        angle_rms: rad, the same for the hub angle (estimate, raw attitude).
        manoeuvre_s: s, the profile's duration.
    """

    t: np.ndarray
    mean_nees: np.ndarray
    band: tuple[float, float]
    rate_rms: dict[str, float]
    angle_rms: dict[str, float]
    manoeuvre_s: float

    @property
    def inside(self) -> float:
        """The fraction of the instants whose mean NEES lies in the band."""
        low, high = self.band
        return float(np.mean((self.mean_nees >= low) & (self.mean_nees <= high)))


def fly(
    seeds: int,
    duration_s: float,
    sensors: SensorParams = DESIGN_SENSORS,
    design: SpacecraftParams = DEFAULT_SPACECRAFT,
    control_dt: float = 1e-3,
    model_error: float = DEFAULT_MODEL_ERROR,
    profile_modes: int = PROFILE_MODES,
) -> dict[str, np.ndarray]:
    """The runs of the module docstring (the profile cancelling ``profile_modes`` modes):
    (steps + 1, seeds) arrays ``t``, ``angle``,
    ``rate`` (true hub), ``measured_angle``, ``measured_rate``, ``estimated_angle``,
    ``estimated_rate``, ``modelled_angle``, ``modelled_rate`` (the true hub motion of the
    modes the filter carries), ``nees`` (NaN between sample instants), and the scalar
    ``manoeuvre_s``."""
    law = build_controller("time-optimal", design, {"n_modes": profile_modes}, control_dt)
    law.plan(0.0, Measurement(-SLEW_RAD, 0.0), Target())
    runs = [replace(sensors, seed=seed) for seed in range(seeds)]
    estimator = design_estimator(design, runs, control_dt, model_error=model_error)
    basis = build_modal_model(design, n_modes=1 + estimator.n_flexible)
    plant = BatchModalPlant(
        [design] * seeds, np.full(seeds, -SLEW_RAD), np.zeros(seeds), control_dt,
        basis=basis, sensors=runs,
    )  # fmt: skip
    steps = round(duration_s / control_dt)
    out = {k: np.empty((steps + 1, seeds)) for k in ("angle", "rate", "measured_angle",
           "measured_rate", "estimated_angle", "estimated_rate", "modelled_angle",
           "modelled_rate", "nees")}  # fmt: skip
    measured = plant.reset()
    estimator.reset(0.0, Measurement(*measured), at_rest=True)
    period = int(estimator.channels.gyro.period_steps.max())
    torque = 0.0
    for k in range(steps + 1):
        t = k * control_dt
        if k:
            measured = plant.step(np.full(seeds, torque))
            estimator.update(t, Measurement(*measured), torque)
        torque = float(law(t, Measurement(0.0, 0.0)))
        truth = plant.hub_state()
        estimate = estimator.estimate
        modelled = tuple(row @ basis.modal_input for row in plant.modal_state(basis))
        for name, value in zip(out, (*truth, *measured, *estimate, *modelled), strict=False):
            out[name][k] = value
        out["nees"][k] = _nees(estimator, modelled, estimate) if k % period == 0 else np.nan
    out["t"] = np.arange(steps + 1) * control_dt
    out["manoeuvre_s"] = np.array(law.manoeuvre_time)
    return out


def _nees(estimator, truth, estimate) -> np.ndarray:
    error = np.stack([estimate[0] - truth[0], estimate[1] - truth[1]], axis=1)
    solved = np.linalg.solve(estimator.hub_covariance, error[..., None])[..., 0]
    return np.sum(error * solved, axis=1)


def _rms(error: np.ndarray) -> float:
    return float(np.sqrt(np.mean(error**2)))


def consistency(seeds: int = 50, duration_s: float = 8.0, **kwargs) -> Consistency:
    """Fly :func:`fly` and measure it (module docstring)."""
    from scipy.stats import chi2

    runs = fly(seeds, duration_s, **kwargs)
    sampled = np.isfinite(runs["nees"][:, 0])
    rest = runs["t"] > float(runs["manoeuvre_s"]) + 0.5
    rate, angle = {}, {}
    for label, window in (("run", slice(None)), ("rest", rest)):
        rate[f"estimate_{label}"] = _rms((runs["estimated_rate"] - runs["rate"])[window])
        rate[f"gyro_{label}"] = _rms((runs["measured_rate"] - runs["rate"])[window])
        rate[f"modelled_{label}"] = _rms((runs["estimated_rate"] - runs["modelled_rate"])[window])
        angle[f"estimate_{label}"] = _rms((runs["estimated_angle"] - runs["angle"])[window])
        angle[f"attitude_{label}"] = _rms((runs["measured_angle"] - runs["angle"])[window])
    dof = 2 * seeds
    band = (chi2.ppf(0.025, dof) / seeds, chi2.ppf(0.975, dof) / seeds)
    return Consistency(
        runs["t"][sampled], runs["nees"][sampled].mean(axis=1), band, rate, angle,
        float(runs["manoeuvre_s"]),
    )  # fmt: skip
