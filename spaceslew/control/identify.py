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

Fit. Gauss-Newton with Levenberg-Marquardt damping on ``q = (ln I_h, ln EI, ln rho,
zeta, theta_0)``, every run at once: the normal equations of all runs are stacked,
``(nsim, 5, 5)``, and solved together; a run stops when its step changes the model by
less than :data:`STEP_TOLERANCE` of its residual (then it is frozen, so a run of a batch
follows exactly the iterations it takes alone). The Jacobian is analytic in ``theta_0``
and through ``EI`` (``omega_k ~ sqrt(EI)``, ``b_k`` independent of EI) and central finite
differences in ``omega_k``, ``zeta``, ``ln I_h`` and ``ln rho``.

Standard errors. The covariance of ``q`` is ``sigma^2 (J^T J)^{-1}`` at the solution,
``sigma = max(angle_sigma, MODEL_ERROR_RAD)`` (the measurement's variance; the model's own
error for exact samples); those of the derived total inertia and first frequency follow
by the delta method with the full covariance.

Refusal (``accepted`` False, the caller flies :data:`FALLBACK`, the design model; its
``modal`` arrays are returned for refused runs), in this order, one reason per run:

* a window shorter than :data:`MIN_WINDOW_PERIODS` of the design first-mode period, or
  fewer than :data:`MIN_SAMPLES_PER_PARAMETER` samples per parameter;
* no convergence within ``max_iterations``;
* a residual inconsistent with the stated noise: reduced chi-square above
  ``1 + CHI2_SIGMAS sqrt(2 / nu)`` (``nu`` samples minus parameters);
* an ill-conditioned fit: the standard error of the total inertia or of the first
  frequency above :data:`MAX_RELATIVE_STD_ERROR` of its value;
* a parameter outside its physical bounds: ``I_h``, ``EI``, ``rho`` within a factor
  :data:`BOUND_FACTOR` of the design's, ``-CHI2_SIGMAS sigma_zeta <= zeta <=``
  :data:`MAX_DAMPING_RATIO`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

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
PARAMETERS = ("hub_inertia", "flexural_rigidity", "linear_density", "damping_ratio", "angle_offset")
#: Flexible modes of the identification model (3: the 4th contributes about 3e-7 rad to
#: the hub angle over the first bang of a 15 deg slew of the default spacecraft).
DEFAULT_N_MODES = 3
#: Hermite elements per appendage of the identification model (16: first three flexible
#: frequencies within 3e-5 relative of the 120-element reference model).
DEFAULT_N_ELEMENTS = 16
#: rad, the model's own error, the noise floor of exact samples.
MODEL_ERROR_RAD = 1e-6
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
STEP_TOLERANCE = 1e-9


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
        iterations: Levenberg-Marquardt iterations taken.
        accepted: True when the identified model may be flown.
        reason: ``""`` when accepted, else why not (one line).
        n_elements: Hermite elements per appendage of the identified model.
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
    iterations: Any
    accepted: Any
    reason: Any
    n_elements: int = DEFAULT_N_ELEMENTS
    fallback: str = FALLBACK

    def modal(self, n_modes: int = DEFAULT_N_MODES) -> tuple[Any, Any, Any]:
        """``(omega, gain, zeta)`` of the identified model with ``n_modes`` FLEXIBLE modes,
        rigid mode first, in the shared model description: ``omega`` rad/s and ``gain``
        1/(kg^0.5*m), ``(n_modes + 1,)`` or ``(nsim, n_modes + 1)``; ``zeta`` 1,
        ``(n_modes,)`` or ``(nsim, n_modes)`` (the fitted ratio, floored at 0). A refused
        run gets the design spacecraft's (undamped) model, :data:`FALLBACK`.
        Gains follow :mod:`spaceslew.reference.modal`'s sign convention (positive tip
        deflection), so the design arrays equal ``build_modal_model``'s at the same
        ``n_elements``.
        """
        raise NotImplementedError

    def spacecraft(self, run: int | None = None) -> SpacecraftParams:
        """The identified spacecraft of one run (``run`` index for a batch; None for a
        single run): the design with the fitted hub inertia, EI and density."""
        raise NotImplementedError


def identify(
    design: SpacecraftParams,
    t: Any,
    angle: Any,
    torque: Any,
    control_dt: float,
    angle_sigma: Any,
    *,
    initial_rate: Any = 0.0,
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
        n_modes: flexible modes of the fitted model (>= 1).
        n_elements: Hermite elements per appendage of the fitted model.
        max_iterations: Levenberg-Marquardt iteration limit.

    Returns:
        The :class:`Identification` (floats when ``angle`` is 1-d).

    Raises:
        ParameterError: a malformed input (shapes, non-finite values, negative noise,
            times outside the torque's span), named in one line.
    """
    raise NotImplementedError

