"""Classical Runge-Kutta (RK4) on oscillators: its stability limits and substeps.

Shared by the modal integrators (:mod:`spaceslew.reference.modal_plant`,
:mod:`spaceslew.reference.rotating`) and MuJoCo's timestep rule
(:mod:`spaceslew.models.timestep`): all three integrate springs whose eigenvalues are
``+-i omega``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "RK4_LEFT_HALF_DISC",
    "RK4_STABILITY_LIMIT",
    "RK4_STEPS_PER_MIN_PERIOD",
    "rk4_ray_limit",
    "rk4_substeps",
]

#: RK4's stability limit on the imaginary axis, ``omega_max dt <= 2 sqrt(2)`` (an undamped
#: model's eigenvalues are ``+-i omega``). The real-axis limit 2.785 does not apply to an
#: oscillator; ``|R(2 sqrt(2) i)| = 1`` exactly.
RK4_STABILITY_LIMIT = 2.0 * math.sqrt(2.0)

#: Radius of the largest closed left half-disc inside RK4's stability region,
#: ``min over arg z in [pi/2, pi] of the boundary radius``: 2.61559 (32.7 deg left of the
#: imaginary axis; rounded down; tests/test_hardware_damping.py scans it). Any eigenvalue
#: of a damped linear system (Re lambda <= 0) with ``|lambda| dt`` at most this is stable.
RK4_LEFT_HALF_DISC = 2.6155

#: RK4 substeps: at least this many per period of the highest retained mode, so an RK4
#: modal plant stays far inside its stability limit and accurate (T_min / 50: the energy
#: drift per 100 first-mode periods is then below 1e-8, tests/test_modal_plant.py).
RK4_STEPS_PER_MIN_PERIOD = 50


def rk4_substeps(omega_max: float, control_dt: float) -> int:
    """RK4 steps per control period (``control_dt`` s): at least
    :data:`RK4_STEPS_PER_MIN_PERIOD` per period of the highest retained mode
    (``omega_max`` rad/s)."""
    min_period = 2 * math.pi / omega_max
    return max(1, math.ceil(control_dt * RK4_STEPS_PER_MIN_PERIOD / min_period))


#: Largest radius RK4's region reaches along any ray of the closed left half-plane
#: (2.95 near 16 deg left of the imaginary axis): the scan of :func:`rk4_ray_limit` ends here.
_RK4_MAX_REACH = 3.0
#: Points of the coarse scan along a ray before its bisection.
_RAY_SCAN_POINTS = 3001


def _rk4_gain(z: np.ndarray) -> np.ndarray:
    """|R(z)|, RK4's amplification ``|1 + z + z^2/2 + z^3/6 + z^4/24|``."""
    return np.asarray(np.abs(1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))))


def rk4_ray_limit(zeta: np.ndarray) -> np.ndarray:
    """The radius ``r`` where the ray ``s (-zeta + i sqrt(1 - zeta^2))``, ``s >= 0``, of a
    mode of damping ratio ``zeta`` (0 <= zeta <= 1) first leaves RK4's stability region:
    a damped eigenvalue ``lambda`` is stable for ``|lambda| dt <= r(zeta)``. ``r(0) = 2
    sqrt(2)`` exactly (:data:`RK4_STABILITY_LIMIT`), ``r(1) = 2.785`` (the real axis).
    A coarse scan, then bisection to 1e-12."""
    z = np.clip(np.asarray(zeta, dtype=np.float64), 0.0, 1.0)
    direction = -z + 1j * np.sqrt(1.0 - z**2)
    s = np.linspace(0.0, _RK4_MAX_REACH, _RAY_SCAN_POINTS)
    outside = _rk4_gain(s[None, :] * direction.reshape(-1, 1)) > 1.0 + 1e-13
    outside[:, 0] = False
    first = np.argmax(outside, axis=1)
    lo, hi = s[first - 1], s[first]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        out = _rk4_gain(mid * direction.ravel()) > 1.0
        lo, hi = np.where(out, lo, mid), np.where(out, mid, hi)
    limit = np.where(z.ravel() == 0.0, RK4_STABILITY_LIMIT, lo)
    return limit.reshape(z.shape)
