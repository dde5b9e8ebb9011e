"""How robust a bang-bang profile is to frequency errors: a mode's residual energy against
its relative frequency error, and the band of errors it tolerates.

The profiles are those of :mod:`spaceslew.control.time_optimal`; the reference energy is
the rigid bang-bang profile's (the same slew, not cancelling any mode).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.control.bang_bang_profile import BangBangProfile
from spaceslew.control.time_optimal import rigid_profile
from spaceslew.errors import ParameterError, require_positive

FloatArray = NDArray[np.float64]

#: Default of :func:`robustness_width`: 5 % of the rigid bang-bang's residual energy.
DEFAULT_THRESHOLD = 0.05


def sensitivity(
    profile: BangBangProfile, omega_nominal: float, gain: float, frequency_errors: ArrayLike
) -> FloatArray:
    """J, a mode's residual energy at ``omega_nominal (1 + frequency_errors)`` (rad/s;
    errors relative) with its modal gain ``gain`` (1/(kg^0.5*m)) unchanged."""
    omega = require_positive("omega_nominal (rad/s)", omega_nominal)
    errors = np.asarray(frequency_errors, dtype=float)
    if not np.all(errors > -1.0):
        raise ParameterError(f"frequency_errors must be > -1 (relative), got {errors!r}")
    return profile.residual_energy(omega * (1.0 + errors), gain)


def robustness_width(
    profile: BangBangProfile,
    omega_nominal: float,
    gain: float = 1.0,
    threshold: float = DEFAULT_THRESHOLD,
    reference_energy: float | None = None,
    max_error: float = 0.5,
) -> tuple[float, float]:
    """%, the band ``(lower <= 0, upper >= 0)`` of relative frequency error about 0 where
    the mode's residual energy stays below ``threshold * reference_energy``.

    ``reference_energy`` (J) defaults to the rigid bang-bang's residual energy in the
    same mode (same slew, ``omega_nominal`` rad/s, ``gain``), so the band then does not
    depend on ``gain``. Clipped at ``+-100 max_error``; ``(0, 0)`` if the mode is not
    cancelled at ``omega_nominal``.
    """
    threshold = require_positive("threshold", threshold)
    if reference_energy is None:
        rigid = rigid_profile(profile.inertia, profile.max_torque, profile.angle)
        reference_energy = float(sensitivity(rigid, omega_nominal, gain, 0.0))
    limit = threshold * require_positive("reference_energy (J)", reference_energy)

    def excess(error: FloatArray) -> FloatArray:
        return sensitivity(profile, omega_nominal, gain, error) / limit - 1.0

    step = min(2e-3, 0.05 / (omega_nominal * profile.duration))  # <= 0.05 rad of phase
    ends = []
    for direction in (-1.0, 1.0):
        grid = direction * np.arange(0.0, max_error + step, step)
        above = np.nonzero(excess(grid) >= 0.0)[0]
        if above.size and above[0] == 0:
            return 0.0, 0.0
        ends.append(
            grid[-1]
            if above.size == 0
            else _brentq()(excess, grid[above[0] - 1], grid[above[0]], xtol=1e-12)
        )
    return 100.0 * float(ends[0]), 100.0 * float(ends[1])


def _brentq() -> Any:
    """``scipy.optimize.brentq``, imported on first use (importing the laws stays free of
    SciPy)."""
    import scipy.optimize

    return scipy.optimize.brentq
