"""In-flight identification: a grey-box least-squares fit of the flown spacecraft.

==============  ===============================================================  ==========
input           hub-angle samples ``angle`` at their instants ``t``               rad, s
input           the torque applied, held over each control period                N*m
input           the samples' 1-sigma white noise ``angle_sigma``                  rad
output          hub inertia, EI, density, damping ratio, angle offset            SI
output          total inertia, first-mode frequency, their standard errors       kg*m^2, Hz
output          ``accepted`` and a one-line ``reason`` per refused run            --
==============  ===============================================================  ==========

Model. The geometry (hub radius, appendage length and count, tip mass) is the design
spacecraft's; the unknowns are ``p = (I_h, EI, rho, zeta, theta_0)``. The hub angle is
that of the modal model of :mod:`spaceslew.reference.modal` for these values
(:mod:`spaceslew.control.beam_family`, batched over runs), rigid mode plus ``n_modes``
flexible modes, each flexible mode with the viscous damping ratio ``zeta``, from rest
(or a rigid rate) at ``t = 0`` under the torque held over each control period:

.. math::

    \\theta(t) = \\theta_0 + \\dot\\theta_0 t + \\sum_{k=0}^{n} b_k^2\\, x_k(t), \\qquad
    \\ddot x_k + 2\\zeta\\omega_k \\dot x_k + \\omega_k^2 x_k = u(t),\\ x_k(0) = \\dot x_k(0) = 0,

with ``b_0^2 = 1 / I_total`` and ``omega_0 = 0`` (:mod:`spaceslew.control.held_response`:
exact per held step).

Fit (:mod:`spaceslew.control.identify_fit`). Gauss-Newton with Levenberg-Marquardt
damping on ``q = (ln I_h, ln EI, ln rho, zeta, theta_0)``, every run at once: the normal
equations of all runs are stacked, ``(nsim, 5, 5)``, and solved together; a run stops
when its step changes the model by less than :data:`STEP_TOLERANCE` of its residual (then
it is frozen, so a run of a batch follows exactly the iterations it takes alone). It
starts from the design with zero damping. The Jacobian
(:mod:`spaceslew.control.identify_model`) is analytic in ``theta_0``, in ``EI``
(``omega_k ~ sqrt(EI)``, ``b_k`` independent of EI) and, by eigen-perturbation of the
one batched eigen-solve, in ``ln I_h`` and ``ln rho``; the responses' derivatives in
``omega_k`` and ``zeta`` are forward differences. ``damping_ratio=`` holds the damping
ratio instead of fitting it (four unknowns); ``damping_exponent=`` states the structure's
damping form, ``zeta_k = zeta (omega_k / omega_1)^e`` (0: one ratio for every mode, 1:
stiffness-proportional), of which only the level is fitted.

Identifiability (docs/identification.md, ``scripts/identify_study.py``). From the first
0.9 s of a 15 deg slew of the default spacecraft at the reference attitude noise (5
arcsec, 100 Hz) all five are identified, ``I_h``, ``EI`` and ``rho`` to about 0.3 %,
0.14 % and 0.33 % (1 sigma), ``zeta`` to 0.0019, though strongly correlated (``rho`` with
``zeta`` +0.99, with ``I_h`` -0.96); what the data fix best are the total inertia (0.13 %)
and the first frequency (0.09 %). In 0.5 s the damping is not identified (standard error
0.005, its own size).

Prediction. :meth:`Identification.modal` gives the identified model in the shared
description (``omega``, ``gain``, ``zeta`` arrays), :meth:`Identification.modal_state`
its state at a later time under the torque flown: what a re-plan starts from.

Standard errors. The covariance of ``q`` is ``sigma^2 (J^T J)^{-1}`` at the solution, with
``sigma^2 = angle_sigma^2 + delta^2 + MODEL_ERROR_RAD^2``: the measurement's variance and
the model's own error, ``delta`` a bound on the hub angle of the modes left out, computed
per run from the element model's other modes at the solution
(:meth:`~spaceslew.control.identify_model.HubAngleModel.evaluate`; 8e-7 rad on the
default spacecraft's first bang, 1.1e-5 rad on a long tip-mass one), so exact samples
get standard errors that bound the truncation's bias. Those of the derived total inertia
and first frequency follow by the delta method with the full covariance.

Refusal (``accepted`` False, the caller flies :data:`FALLBACK`, the design model; its
``modal`` arrays are returned for refused runs), in this order, one reason per run:

* a window shorter than :data:`MIN_WINDOW_PERIODS` of the design first-mode period, or
  fewer than :data:`MIN_SAMPLES_PER_PARAMETER` samples per parameter;
* no convergence within ``max_iterations``;
* a residual inconsistent with the stated noise: reduced chi-square (with ``sigma``
  below) above ``1 + CHI2_SIGMAS sqrt(2 / nu)`` (``nu`` samples minus parameters); a
  residual below the noise is not refused (its standard errors are then conservative);
* an ill-conditioned fit: the standard error of the total inertia or of the first
  frequency above :data:`MAX_RELATIVE_STD_ERROR` of its value;
* a parameter outside its physical bounds: ``I_h``, ``EI``, ``rho`` within a factor
  :data:`BOUND_FACTOR` of the design's, ``-CHI2_SIGMAS sigma_zeta <= zeta <=``
  :data:`MAX_DAMPING_RATIO`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.beam_family import beam_family
from spaceslew.control.held_response import unit_response
from spaceslew.control.identify_fit import FitInputs, fit, summarise
from spaceslew.errors import ParameterError, require_int, require_positive
from spaceslew.params import SpacecraftParams

FloatArray = NDArray[np.float64]

__all__ = [
    "FALLBACK",
    "PARAMETERS",
    "Identification",
    "StandardErrors",
    "identify",
]

#: The model the caller flies when a run's identification is refused.
FALLBACK = "design"
#: The fitted parameters, in the order of the fit's vector (SI: kg*m^2, N*m^2, kg/m, 1, rad).
PARAMETERS = (
    "hub_inertia",
    "flexural_rigidity",
    "linear_density",
    "damping_ratio",
    "angle_offset",
)
#: Flexible modes of the identification model (3: the 4th contributes about 3e-7 rad to
#: the hub angle over the first bang of a 15 deg slew of the default spacecraft).
DEFAULT_N_MODES = 3
#: Hermite elements per appendage of the identification model. 10: the first three
#: flexible frequencies within 1.1e-6, 3.3e-5 and 2.5e-4 relative of the 120-element
#: reference model's, the hub gains within 3e-6 (default spacecraft; a tip-mass one does
#: better); the batched eigen-solve of 1,000 runs then costs about 0.07 s (one thread).
DEFAULT_N_ELEMENTS = 10
#: rad, the model's round-off floor, added to the noise and the truncation bound.
MODEL_ERROR_RAD = 1e-9
#: Shortest window, as a fraction of the design first-mode period.
MIN_WINDOW_PERIODS = 0.25
#: Fewest samples per fitted parameter.
MIN_SAMPLES_PER_PARAMETER = 4
#: Refusal thresholds (module docstring).
CHI2_SIGMAS = 6.0
MAX_RELATIVE_STD_ERROR = 0.05
BOUND_FACTOR = 2.0
MAX_DAMPING_RATIO = 0.3
#: Iteration limit and the convergence rule (module docstring).
DEFAULT_MAX_ITERATIONS = 40
STEP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class StandardErrors:
    """1-sigma standard errors of an :class:`Identification`'s values (same units), floats
    for one run or ``(nsim,)`` arrays."""

    hub_inertia: Any
    flexural_rigidity: Any
    linear_density: Any
    damping_ratio: Any
    angle_offset: Any
    total_inertia: Any
    first_frequency: Any


@dataclass(frozen=True, eq=False)
class Identification:
    """The result of :func:`identify`: floats for one run, ``(nsim,)`` arrays for a batch.

    Attributes:
        design: the design spacecraft (its geometry was held; its values are the fallback).
        hub_inertia: kg*m^2, fitted.
        flexural_rigidity: N*m^2, fitted EI.
        linear_density: kg/m, fitted.
        damping_ratio: 1, fitted (one ratio for every flexible mode).
        angle_offset: rad, fitted hub angle at ``t = 0``.
        total_inertia: kg*m^2, ``I_h`` plus the appendages and tip masses, rigid.
        first_frequency: Hz, the first flexible mode's.
        std_error: the standard errors of all the above.
        correlation: the correlation matrix of the five fitted parameters (order
            :data:`PARAMETERS`), ``(5, 5)`` or ``(nsim, 5, 5)``.
        reduced_chi2: the fit quality, ``sum(residual^2) / (nu sigma^2)`` (about 1 for a
            fit consistent with the stated noise).
        residual_rms: rad, RMS of the residuals.
        model_error: rad, the bound on the hub angle of the modes left out (``delta``).
        iterations: Levenberg-Marquardt iterations taken.
        design_angle_offset: rad, the angle offset that best fits the design model (its
            fallback's; the offset is linear, so this fit never fails).
        initial_rate: rad/s, the rigid rate at ``t = 0`` the fit assumed.
        accepted: True when the identified model may be flown.
        reason: ``""`` when accepted, else why not (one line).
        n_elements: Hermite elements per appendage of the identified model.
        damping_exponent: the modes' damping ratios are ``damping_ratio (omega_k /
            omega_1)^damping_exponent`` (:func:`identify`).
        fallback: what a refused run flies (:data:`FALLBACK`).
    """

    design: SpacecraftParams
    hub_inertia: Any
    flexural_rigidity: Any
    linear_density: Any
    damping_ratio: Any
    angle_offset: Any
    total_inertia: Any
    first_frequency: Any
    std_error: StandardErrors
    correlation: Any
    reduced_chi2: Any
    residual_rms: Any
    model_error: Any
    iterations: Any
    design_angle_offset: Any
    initial_rate: Any
    accepted: Any
    reason: Any
    n_elements: int = DEFAULT_N_ELEMENTS
    damping_exponent: float = 0.0
    fallback: str = FALLBACK

    def modal(
        self, n_modes: int = DEFAULT_N_MODES, n_elements: int | None = None
    ) -> tuple[Any, Any, Any]:
        """``(omega, gain, zeta)`` of the identified model with ``n_modes`` FLEXIBLE modes,
        rigid mode first, in the shared model description: ``omega`` rad/s and ``gain``
        1/(kg^0.5*m), ``(n_modes + 1,)`` or ``(nsim, n_modes + 1)``; ``zeta`` 1,
        ``(n_modes,)`` or ``(nsim, n_modes)`` (the fitted ratio floored at 0, times
        ``(omega_k / omega_1)^damping_exponent``). A refused
        run gets the design spacecraft's (undamped) model, :data:`FALLBACK`.
        Gains follow :mod:`spaceslew.reference.modal`'s sign convention (positive tip
        deflection), so the design arrays equal ``build_modal_model``'s at the same
        ``n_elements`` (default: the identification's, :attr:`n_elements`; more give
        the higher modes more accurately, at one eigen-solve per run).
        """
        accepted = np.atleast_1d(self.accepted)
        design = self.design
        hub, ei, rho = (
            np.where(accepted, np.atleast_1d(value), fallback)
            for value, fallback in (
                (self.hub_inertia, design.hub_inertia),
                (self.flexural_rigidity, design.flexural_rigidity),
                (self.linear_density, design.linear_density),
            )
        )
        family = beam_family(design, n_elements or self.n_elements)
        omega, gain = family.modes(hub, ei, rho, n_modes)
        ratio = np.where(accepted, np.maximum(np.atleast_1d(self.damping_ratio), 0.0), 0.0)
        zeta = ratio[:, None] * (omega[:, 1:] / omega[:, 1:2]) ** self.damping_exponent
        if np.ndim(self.accepted) == 0:
            return omega[0], gain[0], zeta[0]
        return omega, gain, zeta

    def modal_state(
        self,
        t: float,
        torque: Any,
        control_dt: float,
        n_modes: int = DEFAULT_N_MODES,
        n_elements: int | None = None,
    ) -> tuple[Any, Any]:
        """``(eta, eta_dot)`` at ``t`` s on the model of :meth:`modal` (kg^0.5*m and per
        s, ``(n_modes + 1,)`` or ``(nsim, n_modes + 1)``): the rigid mode from the fitted
        angle offset and initial rate (a refused run: the design model from its own
        offset), each mode driven from rest by ``torque`` (N*m held over each control
        period, ``(m_steps,)`` or ``(m_steps, nsim)``, covering ``[0, t]``): ``eta_k =
        b_k x_k``, with ``x_k`` of :mod:`spaceslew.control.held_response`. The hub angle
        is ``gain @ eta``; the prediction the adaptive law re-plans from.
        """
        omega, gain, zeta = (np.atleast_2d(a) for a in self.modal(n_modes, n_elements))
        held = np.asarray(torque, dtype=float).reshape(np.shape(torque)[0], -1)
        held = np.broadcast_to(held, (held.shape[0], omega.shape[0]))
        ratios = np.concatenate([np.zeros((omega.shape[0], 1)), zeta], axis=1)
        x, v = unit_response(omega, ratios, held, control_dt, np.array([float(t)]))
        eta, eta_dot = gain * x[:, 0], gain * v[:, 0]
        accepted = np.atleast_1d(self.accepted)
        offset = np.where(accepted, self.angle_offset, self.design_angle_offset)
        rate = np.atleast_1d(self.initial_rate)
        eta[:, 0] += (offset + rate * t) / gain[:, 0]
        eta_dot[:, 0] += rate / gain[:, 0]
        if np.ndim(self.accepted) == 0:
            return eta[0], eta_dot[0]
        return eta, eta_dot

    def spacecraft(self, run: int | None = None) -> SpacecraftParams:
        """The spacecraft of :meth:`modal` for one run (``run`` an index for a batch, None
        for a single run): the design with the fitted hub inertia, EI and density, or the
        design itself (:data:`FALLBACK`) if the run was refused."""
        batch = np.ndim(self.accepted) > 0
        if batch != (run is not None):
            raise ParameterError(
                f"run must be {'an index' if batch else 'None'} for this identification, "
                f"got {run!r}"
            )
        pick = (lambda v: np.asarray(v)[run]) if batch else (lambda v: v)
        if not bool(pick(self.accepted)):
            return self.design
        return replace(
            self.design,
            hub_inertia=float(pick(self.hub_inertia)),
            flexural_rigidity=float(pick(self.flexural_rigidity)),
            linear_density=float(pick(self.linear_density)),
        )


def identify(
    design: SpacecraftParams,
    t: Any,
    angle: Any,
    torque: Any,
    control_dt: float,
    angle_sigma: Any,
    *,
    initial_rate: Any = 0.0,
    damping_ratio: float | None = None,
    damping_exponent: float = 0.0,
    n_modes: int = DEFAULT_N_MODES,
    n_elements: int = DEFAULT_N_ELEMENTS,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
) -> Identification:
    """Fit the flown spacecraft to hub-angle samples under a known held torque.

    Args:
        design: the design spacecraft: its geometry is held, its hub inertia, EI and
            density start the fit and bound it (module docstring).
        t: s, ``(m,)`` instants the samples were TAKEN (a delayed sensor's sample is
            dated when taken, not when used), from the start of ``torque``, in
            ``[0, m_steps control_dt]``, increasing.
        angle: rad, hub-angle samples, ``(m,)`` for one run or ``(m, nsim)``.
        torque: N*m, the torque applied over each control period ``[k dt, (k + 1) dt)``,
            ``(m_steps,)`` or ``(m_steps, nsim)``.
        control_dt: s, the control period.
        angle_sigma: rad, the samples' 1-sigma white noise (>= 0; 0: exact samples),
            float or ``(nsim,)``.
        initial_rate: rad/s, the hub's rigid rate at ``t = 0`` (flexible modes at rest).
        damping_ratio: None to fit the damping ratio; a value in ``[0, MAX_DAMPING_RATIO]``
            to hold it there (its standard error is then 0): a window much shorter than
            a mode-1 period hardly tells damping (docs/identification.md).
        damping_exponent: ``e`` (>= 0) of the flexible modes' damping ratios, ``zeta_k =
            zeta (omega_k / omega_1)^e``, ``zeta`` the fitted (mode 1's): 0, one ratio for
            every mode (the modal plants' ``[structure] damping_ratio``); 1,
            stiffness-proportional, Kelvin-Voigt material damping (the MuJoCo chain's
            hinge dampers). The form is the structure's, known; only its level is fitted.
        n_modes: flexible modes of the fitted model (>= 1).
        n_elements: Hermite elements per appendage of the fitted model.
        max_iterations: Levenberg-Marquardt iteration limit.

    Returns:
        The :class:`Identification` (floats when ``angle`` is 1-d).

    Cost: linear in runs x samples x iterations (about 7). 1,000 runs of 91 samples (0.9 s
    at 100 Hz) took 1.2-4.6 s on one thread of the shared 2-core machine, of 901 samples
    (1 kHz) 26-37 s: decimate exact samples. Call it with one BLAS thread
    (``threadpoolctl.threadpool_limits(1)``, as the campaign runners do): the stacked
    small eigen-solves run about ten times slower multi-threaded.

    Raises:
        ParameterError: a malformed input (shapes, non-finite values, negative noise,
            times outside the torque's span), named in one line.
    """
    inputs = _checked_inputs(
        design, t, angle, torque, control_dt, angle_sigma, initial_rate, n_modes, n_elements
    )
    if damping_ratio is not None:
        held = require_positive("damping_ratio", damping_ratio, allow_zero=True)
        if held > MAX_DAMPING_RATIO:
            raise ParameterError(
                f"damping_ratio must be <= {MAX_DAMPING_RATIO} to be held, got {damping_ratio!r}"
            )
        inputs = replace(inputs, held_damping=held)
    exponent = require_positive("damping_exponent", damping_exponent, allow_zero=True)
    inputs = replace(inputs, damping_exponent=exponent)
    require_int("max_iterations", max_iterations, minimum=1)
    short = _window_refusal(inputs)
    values = fit(inputs, max_iterations, short is not None, STEP_TOLERANCE)
    columns = summarise(inputs, values, _thresholds(), short)
    single = np.ndim(angle) == 1
    return _identification(design, n_elements, exponent, columns, single)


def _thresholds() -> dict[str, float]:
    return {
        "model_error": MODEL_ERROR_RAD,
        "chi2_sigmas": CHI2_SIGMAS,
        "max_relative_std_error": MAX_RELATIVE_STD_ERROR,
        "bound_factor": BOUND_FACTOR,
        "max_damping_ratio": MAX_DAMPING_RATIO,
    }


def _window_refusal(inputs: FitInputs) -> str | None:
    """Why the window is too short for any run (None: long enough)."""
    t, design = inputs.t, inputs.family.design
    omega, _ = inputs.family.modes(
        design.hub_inertia, design.flexural_rigidity, design.linear_density, 1
    )
    period = 2.0 * math.pi / float(omega[1])
    window = float(t[-1] - t[0]) if t.size else 0.0
    if window < MIN_WINDOW_PERIODS * period:
        return (
            f"window {window:.3g} s is shorter than {MIN_WINDOW_PERIODS:g} design mode-1 "
            f"periods ({MIN_WINDOW_PERIODS * period:.3g} s)"
        )
    needed = MIN_SAMPLES_PER_PARAMETER * len(PARAMETERS)
    if t.size < needed:
        return f"{t.size} samples, fewer than {needed} ({MIN_SAMPLES_PER_PARAMETER} per parameter)"
    return None


def _checked_inputs(
    design: SpacecraftParams,
    t: Any,
    angle: Any,
    torque: Any,
    control_dt: float,
    angle_sigma: Any,
    initial_rate: Any,
    n_modes: int,
    n_elements: int,
) -> FitInputs:
    """The inputs as arrays of the batch shapes, each checked (one-line errors)."""
    if not isinstance(design, SpacecraftParams):
        raise ParameterError(f"design must be SpacecraftParams, got {type(design).__name__}")
    dt = require_positive("control_dt", control_dt)
    require_int("n_modes", n_modes, minimum=1)
    require_int("n_elements", n_elements, minimum=1)
    if n_modes > 2 * n_elements:
        raise ParameterError(f"n_modes must be <= 2 n_elements = {2 * n_elements}, got {n_modes}")
    times = _finite_array("t", t, ndim=(1,))
    if np.any(np.diff(times) <= 0.0):
        raise ParameterError("t must be strictly increasing")
    samples = _finite_array("angle", angle, ndim=(1, 2))
    if samples.shape[0] != times.size:
        raise ParameterError(f"angle must have len(t) = {times.size} rows, got {samples.shape}")
    samples = samples.reshape(times.size, -1)
    nsim = samples.shape[1]
    held = _finite_array("torque", torque, ndim=(1, 2)).reshape(np.shape(torque)[0], -1)
    if held.shape[1] not in (1, nsim) or (np.ndim(torque) == 2) != (np.ndim(angle) == 2):
        raise ParameterError(f"torque {np.shape(torque)} does not match angle {np.shape(angle)}")
    held = np.broadcast_to(held, (held.shape[0], nsim))
    end = held.shape[0] * dt
    if times.size and (times[0] < 0.0 or times[-1] > end * (1.0 + 1e-12)):
        raise ParameterError(
            f"t must lie in [0, {end!r}] s (the torque's span), got {times[0]!r}..{times[-1]!r} s"
        )
    sigma = _per_run("angle_sigma", angle_sigma, nsim)
    if np.any(sigma < 0.0):
        raise ParameterError(f"angle_sigma must be >= 0 rad, got {angle_sigma!r}")
    rate = _per_run("initial_rate", initial_rate, nsim)
    family = beam_family(design, n_elements)
    return FitInputs(family, times, samples.T.copy(), held, dt, sigma, rate, n_modes)


def _finite_array(name: str, value: Any, ndim: tuple[int, ...]) -> FloatArray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an array of real numbers, got {value!r}") from None
    if array.ndim not in ndim:
        raise ParameterError(
            f"{name} must have {' or '.join(map(str, ndim))} dimension(s), got shape {array.shape}"
        )
    if array.size == 0 or not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be a non-empty array of finite values")
    return array


def _per_run(name: str, value: Any, nsim: int) -> FloatArray:
    array = _finite_array(name, np.atleast_1d(value), ndim=(1,))
    if array.size not in (1, nsim):
        raise ParameterError(f"{name} must be a float or ({nsim},), got shape {array.shape}")
    return np.broadcast_to(array, (nsim,)).astype(float)


def _identification(
    design: SpacecraftParams,
    n_elements: int,
    damping_exponent: float,
    columns: dict[str, Any],
    single: bool,
) -> Identification:
    """The :class:`Identification` of the fitted ``columns`` (floats for one run)."""
    first: Any = (
        (lambda v: v[0].item() if np.ndim(v[0]) == 0 else v[0]) if single else (lambda v: v)
    )
    errors = StandardErrors(**{k: first(v) for k, v in columns["std_error"].items()})
    reason = columns["reason"]
    return Identification(
        design=design,
        **{
            name: first(columns[name])
            for name in (*PARAMETERS, "total_inertia", "first_frequency")
        },
        std_error=errors,
        correlation=first(columns["correlation"]),
        reduced_chi2=first(columns["reduced_chi2"]),
        residual_rms=first(columns["residual_rms"]),
        model_error=first(columns["model_error"]),
        iterations=first(columns["iterations"]),
        design_angle_offset=first(columns["design_angle_offset"]),
        initial_rate=first(columns["initial_rate"]),
        accepted=first(columns["accepted"]),
        reason=reason[0] if single else tuple(reason),
        n_elements=n_elements,
        damping_exponent=damping_exponent,
    )
