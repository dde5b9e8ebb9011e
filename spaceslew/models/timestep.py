"""Integrator choice and the stable timestep of a MuJoCo model with joint springs.

MuJoCo integrates joint springs explicitly with every integrator used here, so a
timestep ``dt`` is stable only if ``omega_max * dt`` lies inside the integrator's
stability region, ``omega_max`` (rad/s) being the highest natural frequency of the
model linearised about rest (the undamped modes have eigenvalues ``+-i omega``):

* semi-implicit Euler (MuJoCo's ``Euler``; ``implicit`` and ``implicitfast`` are the
  same update when the model has no damping): ``omega dt < 2``;
* classical fourth-order Runge-Kutta: ``|R(i y)| <= 1`` for ``y <= 2 sqrt(2) = 2.828``
  on the imaginary axis (2.785 on the negative real axis, irrelevant without damping).

The default timestep is :data:`TIMESTEP_SAFETY` times the limit; a user timestep is
refused above :data:`ACCEPT_FRACTION` times the limit (the 10 % allowance covers the
stiffening of the linear estimate by rotation and large deflections). The default
integrator was chosen by measurement (``scripts/integrator_study.py``,
``models/README.md``, "Integrator and timestep").
"""

from __future__ import annotations

import math

import mujoco

from spaceslew.errors import ParameterError, TimestepError, require_positive
from spaceslew.reference.rk4 import RK4_STABILITY_LIMIT

#: MuJoCo integrators accepted by the builders, by their MJCF names.
INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
}
#: Largest stable ``omega * dt`` of each integrator for an undamped oscillator.
STABILITY_LIMIT: dict[str, float] = {
    "RK4": RK4_STABILITY_LIMIT,  # 2 sqrt(2): the RK4 region's reach on the imaginary axis
    "implicitfast": 2.0,
    "implicit": 2.0,
    "Euler": 2.0,
}
#: The project's integrator (measured: models/README.md, "Integrator and timestep").
DEFAULT_INTEGRATOR = "RK4"
#: Default timestep as a fraction of the stability limit (measured, same section).
TIMESTEP_SAFETY = 0.75
#: A user timestep above this fraction of the stability limit is refused.
ACCEPT_FRACTION = 0.9


#: The highest natural frequency of a chain model of a uniform appendage (N rigid
#: segments, calibrated hinge springs), in units of (N/L)^2 sqrt(EI/rho): measured
#: 8.2-8.8 for N = 4-40 with the per-hinge springs (8.81-8.87 with the single factor,
#: N = 5-160), 6.6-6.9 with 0.5 kg tip masses (``scripts/cost_model.py``). An estimate:
#: :mod:`spaceslew.sim.cost` halves it for its check before a model is built.
CHAIN_FREQUENCY_RATIO = 8.8


def chain_frequency_estimate(
    length: float, flexural_rigidity: float, linear_density: float, n_segments: int
) -> float:
    """rad/s, a chain model's highest natural frequency from its parameters alone (no
    model is built): ``CHAIN_FREQUENCY_RATIO (N/L)^2 sqrt(EI/rho)``."""
    return (
        CHAIN_FREQUENCY_RATIO
        * (n_segments / length) ** 2
        * math.sqrt(flexural_rigidity / linear_density)
    )


def check_integrator(integrator: str) -> str:
    """Return ``integrator`` if it is one of :data:`INTEGRATORS`, else raise."""
    if integrator not in INTEGRATORS:
        raise ParameterError(
            f"integrator must be one of {sorted(INTEGRATORS)}, got {integrator!r}"
        )
    return integrator


def stability_limit(omega_max: float, integrator: str) -> float:
    """s, the largest stable timestep ``STABILITY_LIMIT[integrator] / omega_max``."""
    omega = require_positive("omega_max", omega_max)
    return STABILITY_LIMIT[check_integrator(integrator)] / omega


def max_accepted_timestep(omega_max: float, integrator: str) -> float:
    """s, the largest user timestep accepted: ``ACCEPT_FRACTION`` times the limit."""
    return ACCEPT_FRACTION * stability_limit(omega_max, integrator)


def default_timestep(omega_max: float, integrator: str) -> float:
    """s, the default timestep ``TIMESTEP_SAFETY`` times the stability limit."""
    return TIMESTEP_SAFETY * stability_limit(omega_max, integrator)


def resolve_timestep(omega_max: float, integrator: str, timestep: float | None = None) -> float:
    """The default timestep when ``timestep`` is None, else ``timestep`` validated.

    Raises:
        TimestepError: naming the value and the limit, if ``timestep`` is not positive
            or above :func:`max_accepted_timestep`.
    """
    if timestep is None:
        return default_timestep(omega_max, integrator)
    try:
        dt = require_positive("timestep", timestep)
    except ParameterError as exc:
        raise TimestepError(str(exc)) from None
    limit = max_accepted_timestep(omega_max, integrator)
    if dt > limit:
        raise TimestepError(
            f"timestep {dt:.6g} s is above the stable limit {limit:.6g} s of the {integrator} "
            f"integrator ({ACCEPT_FRACTION} x {STABILITY_LIMIT[integrator]:.4g} / omega_max, "
            f"omega_max = {omega_max:.6g} rad/s, the model's highest natural frequency)"
        )
    return dt


def substeps_for_period(omega_max: float, integrator: str, period: float) -> int:
    """The fewest physics steps per control ``period`` (s) at or below the default timestep.

    The physics timestep is then ``period / substeps``: the largest timestep not above
    :func:`default_timestep` that divides the period into an integer number of steps.
    """
    require_positive("control period", period)
    return max(1, math.ceil(period / default_timestep(omega_max, integrator) - 1e-9))
