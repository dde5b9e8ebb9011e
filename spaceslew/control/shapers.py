"""Input shapers: ZV, ZVD and EI impulse sequences, their design and their sensitivity.

An input shaper is a sequence of impulses ``(t_i, A_i)``, ``t_0 = 0``, ``A_i > 0``,
``sum A_i = 1``. Convolving a command with it, ``u_s(t) = sum_i A_i u(t - t_i)``, keeps
the command's peak (``|u_s| <= max |u|``) and its final value, and delays it by at most
the shaper's duration ``t_N``. The controllers that fly a shaped command are in
:mod:`spaceslew.control.shaping`.

Residual vibration
------------------
A damped oscillator (natural frequency ``omega``, damping ratio ``zeta``, damped
frequency ``omega_d = omega sqrt(1 - zeta^2)``) hit by the impulse sequence rings after
``t_N`` with the amplitude of a single unit impulse times the ratio

.. math::

    V(\\omega, \\zeta) = e^{-\\zeta\\omega t_N}
        \\sqrt{\\Big(\\sum_i A_i e^{\\zeta\\omega t_i}\\cos\\omega_d t_i\\Big)^2
             + \\Big(\\sum_i A_i e^{\\zeta\\omega t_i}\\sin\\omega_d t_i\\Big)^2}
        = |Z(\\omega)|, \\qquad
    Z(\\omega) = \\sum_i A_i e^{\\omega c (t_i - t_N)}, \\quad c = \\zeta + i\\sqrt{1-\\zeta^2},

(the standard percentage residual vibration, Singer & Seering 1990). By linearity the
same ratio holds for any command: after the shaped command has ended, each mode of an
undamped structure rings with ``V(omega_k)`` times the amplitude the unshaped command
leaves (tested on the modal plant in ``tests/test_shaping.py``).

Shapers (own derivations; ``K = exp(-zeta pi / sqrt(1 - zeta^2))``, half period
``tau = pi / omega_d``)
---------------------------------------------------------------------------------------
* ZV (order 1) and ZVD (order 2) are the binomial family: impulses at ``k tau``,
  amplitudes ``C(n, k) K^k / (1 + K)^n``. At the design frequency every term of ``Z`` is
  real, ``Z = (K/(1+K))^n sum_k C(n,k) (-1)^(n-k) = 0``, and for ZVD also
  ``dZ/domega = 0``: the sensitivity curve is flat there. ZV * ZV = ZVD.
* EI (extra insensitive, vibration tolerance ``V``): three impulses whose vibration is
  exactly ``V`` at the design frequency, with zero slope there (a local maximum), and
  exactly zero at one frequency below and one above it. Undamped, the symmetric
  sequence ``t = (0, T/2, T)``, ``A = ((1+V)/4, (1-V)/2, (1+V)/4)`` (``T = 2 pi/omega``)
  satisfies this in closed form (``Z = e^{-i x}[(1+V)/2 cos x + (1-V)/2]``,
  ``x = omega T/2``). Damped, the seven conditions (sum, value, slope, two complex zeros)
  on the seven unknowns (three amplitudes, two times, two zero frequencies) are solved
  by Newton's method, continued in ``zeta`` from the undamped solution.
* Several modes: the convolution of one shaper per mode (impulse times add, amplitudes
  multiply); its vibration is the product of the factors', so it is zero at every
  design frequency.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spaceslew.errors import (
    ParameterError,
    require_finite,
    require_in_unit_interval,
    require_positive,
)

if TYPE_CHECKING:
    from spaceslew.reference.modal import ModalModel

FloatArray = NDArray[np.float64]

#: Shaper kinds and the order of the binomial (ZV-family) ones.
KINDS = ("zv", "zvd", "ei")
_ZV_ORDER = {"zv": 1, "zvd": 2}
#: Default EI vibration tolerance V (5 %, the value common in the input-shaping literature).
DEFAULT_EI_TOLERANCE = 0.05
#: Relative tolerance on sum(A_i) = 1 and on merging coincident impulse times.
_SUM_TOL = 1e-12
_TIME_MERGE_TOL = 1e-12
#: Damping-ratio steps of the EI continuation from the undamped solution.
_EI_ZETA_STEP = 0.02
#: Residual of the EI conditions accepted from Newton's method.
_EI_RESIDUAL_TOL = 1e-12


@dataclass(frozen=True)
class Shaper:
    """An impulse sequence with positive amplitudes summing to 1.

    Attributes:
        times: s, impulse times, strictly increasing, ``times[0] = 0``.
        amplitudes: dimensionless, positive, summing to 1.
        kind: ``"zv"``, ``"zvd"``, ``"ei"`` (or another label, e.g. for the identity).
        design_omegas: rad/s, the natural frequencies it was designed for (one per mode).
        zeta: design damping ratio.
        tolerance: EI vibration tolerance V (0 for ZV and ZVD).
    """

    times: tuple[float, ...]
    amplitudes: tuple[float, ...]
    kind: str
    design_omegas: tuple[float, ...] = ()
    zeta: float = 0.0
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        times, amps = tuple(map(float, self.times)), tuple(map(float, self.amplitudes))
        if not times or len(times) != len(amps):
            raise ParameterError(
                f"a shaper needs as many times as amplitudes (>= 1), got {len(times)} times "
                f"and {len(amps)} amplitudes"
            )
        if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ParameterError(f"shaper times must start at 0 and increase, got {times}")
        if min(amps) <= 0.0 or abs(sum(amps) - 1.0) > _SUM_TOL * len(amps):
            raise ParameterError(f"shaper amplitudes must be > 0 and sum to 1, got {amps}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "amplitudes", amps)

    @property
    def duration(self) -> float:
        """s, the time of the last impulse: the delay the shaper adds."""
        return self.times[-1]

    def residual_vibration(self, omegas: ArrayLike, zeta: float | None = None) -> FloatArray:
        """``V(omega, zeta)`` of the module docstring at natural frequencies ``omegas``.

        Args:
            omegas: rad/s, natural frequencies of the plant (any shape, each >= 0).
            zeta: the plant's damping ratio (default: the design damping).
        """
        zeta = self.zeta if zeta is None else _checked_zeta(zeta)
        return np.abs(_vibration_phasor(self.times, self.amplitudes, omegas, zeta))

    def convolve(self, other: Shaper) -> Shaper:
        """The shaper of both in series: times add, amplitudes multiply (merged if equal)."""
        pairs = sorted(
            (t + s, a * b)
            for t, a in zip(self.times, self.amplitudes, strict=True)
            for s, b in zip(other.times, other.amplitudes, strict=True)
        )
        scale = max(self.duration + other.duration, 1.0)
        times, amps = [pairs[0][0]], [pairs[0][1]]
        for t, a in pairs[1:]:
            if t - times[-1] <= _TIME_MERGE_TOL * scale:
                amps[-1] += a
            else:
                times.append(t)
                amps.append(a)
        total = sum(amps)
        kind = self.kind if self.kind == other.kind else f"{self.kind}*{other.kind}"
        return Shaper(
            tuple(times),
            tuple(a / total for a in amps),
            kind,
            self.design_omegas + other.design_omegas,
            self.zeta,
            max(self.tolerance, other.tolerance),
        )

    def settings(self) -> dict[str, float | str | bool]:
        """Scalar description for metadata (the frequencies as a comma-separated string)."""
        return {
            "shaper": self.kind,
            "shaper_omegas": ",".join(f"{w!r}" for w in self.design_omegas),
            "shaper_zeta": self.zeta,
            "shaper_tolerance": self.tolerance,
            "shaper_duration": self.duration,
            "shaper_impulses": len(self.times),
        }


IDENTITY = Shaper((0.0,), (1.0,), "unshaped")


def _vibration_phasor(
    times: ArrayLike, amplitudes: ArrayLike, omegas: ArrayLike, zeta: float
) -> NDArray[np.complex128]:
    """``Z(omega) = sum_i A_i exp(omega c (t_i - t_N))``, ``c = zeta + i sqrt(1 - zeta^2)``."""
    omega = np.asarray(omegas, dtype=float)
    c = complex(zeta, math.sqrt(1.0 - zeta * zeta))
    delays = np.asarray(times, dtype=float)
    delays = delays - delays[-1]
    phases = np.exp(np.multiply.outer(omega * c, delays))
    return phases @ np.asarray(amplitudes, dtype=float)


def _checked_omega(omega: object) -> float:
    return require_positive("omega (natural frequency, rad/s)", omega)


def _checked_zeta(zeta: object) -> float:
    return require_in_unit_interval("zeta (damping ratio)", zeta)


def _checked_tolerance(tolerance: object) -> float:
    value = require_finite("tolerance (EI vibration tolerance V)", tolerance)
    if not 0.0 < value < 1.0:
        raise ParameterError(f"EI vibration tolerance V must satisfy 0 < V < 1, got {tolerance!r}")
    return value


def _checked_kind(kind: object) -> str:
    if kind not in KINDS:
        raise ParameterError(f"unknown shaper kind {kind!r}; available kinds: {list(KINDS)}")
    return str(kind)


def zv_family(omega: float, zeta: float = 0.0, order: int = 1) -> Shaper:
    """ZV (``order`` 1), ZVD (2), ZVDD (3) ...: impulses ``C(n,k) K^k/(1+K)^n`` at ``k tau``.

    Args:
        omega: rad/s, design natural frequency.
        zeta: design damping ratio, ``0 <= zeta < 1``.
        order: number of zero-derivative conditions plus one (>= 1).
    """
    omega, zeta = _checked_omega(omega), _checked_zeta(zeta)
    root = math.sqrt(1.0 - zeta * zeta)
    K, tau = math.exp(-zeta * math.pi / root), math.pi / (omega * root)
    weights = [math.comb(order, k) * K**k for k in range(order + 1)]
    kind = {1: "zv", 2: "zvd"}.get(order, "zv" + "d" * (order - 1))
    return Shaper(
        tuple(k * tau for k in range(order + 1)),
        tuple(w / sum(weights) for w in weights),
        kind,
        (omega,),
        zeta,
    )


def ei(omega: float, zeta: float = 0.0, tolerance: float = DEFAULT_EI_TOLERANCE) -> Shaper:
    """The three-impulse extra-insensitive shaper (module docstring).

    Raises:
        ParameterError: bad inputs, or no EI sequence found for this damping.
    """
    omega, zeta = _checked_omega(omega), _checked_zeta(zeta)
    V = _checked_tolerance(tolerance)
    x_zero = math.acos(-(1.0 - V) / (1.0 + V))  # undamped zeros at omega x / pi
    unknowns = np.array(
        [(1 + V) / 4, (1 - V) / 2, (1 + V) / 4, 0.5, 1.0, x_zero / math.pi, 2 - x_zero / math.pi]
    )  # amplitudes, t2 and t3 in design periods, zero frequencies in design frequencies
    steps = max(1, math.ceil(zeta / _EI_ZETA_STEP)) if zeta > 0.0 else 0
    for z in np.linspace(0.0, zeta, steps + 1)[1:]:
        unknowns = _solve_ei(unknowns, float(z), V, zeta)
    period = 2.0 * math.pi / omega
    A1, A2, A3, t2, t3 = unknowns[:5]
    return Shaper((0.0, t2 * period, t3 * period), (A1, A2, A3), "ei", (omega,), zeta, V)


def _ei_conditions(p: FloatArray, zeta: float, V: float) -> FloatArray:
    """The seven EI conditions in units of the design frequency (omega = 1, T = 2 pi)."""
    amps, times = p[:3], 2.0 * math.pi * np.array([0.0, p[3], p[4]])
    c = complex(zeta, math.sqrt(1.0 - zeta * zeta))
    delays = times - times[-1]
    z_design = np.sum(amps * np.exp(c * delays))
    slope = np.sum(amps * c * delays * np.exp(c * delays))  # dZ/domega at omega = 1
    zeros = _vibration_phasor(times, amps, p[5:7], zeta)
    return np.array(
        [
            amps.sum() - 1.0,
            abs(z_design) - V,
            (np.conj(z_design) * slope).real,  # d|Z|/domega = Re(conj(Z) Z') / |Z|
            zeros[0].real,
            zeros[0].imag,
            zeros[1].real,
            zeros[1].imag,
        ]
    )


def _solve_ei(guess: FloatArray, zeta: float, V: float, requested: float) -> FloatArray:
    """Newton (MINPACK hybrid) on the EI conditions at damping ``zeta`` of the continuation."""
    import scipy.optimize  # deferred: keeps `spaceslew --help` fast

    with np.errstate(over="ignore", invalid="ignore"):
        solution = scipy.optimize.root(
            _ei_conditions, guess, args=(zeta, V), method="hybr", options={"xtol": 1e-15}
        )
        p = solution.x
        residual = float(np.max(np.abs(_ei_conditions(p, zeta, V))))
    ordered = 0.0 < p[3] < p[4] and p[5] < 1.0 < p[6]
    if not residual <= _EI_RESIDUAL_TOL or min(p[:3]) <= 0.0 or not ordered:
        raise ParameterError(
            f"no three-impulse EI shaper with positive amplitudes for zeta = {requested!r}, "
            f"V = {V!r} (the continuation in zeta fails at {zeta:.3g}, Newton residual "
            f"{residual:.3g}); use a smaller damping ratio"
        )
    return p


def design_shaper(
    kind: str, omega: float, zeta: float = 0.0, tolerance: float = DEFAULT_EI_TOLERANCE
) -> Shaper:
    """The ``kind`` shaper (``"zv"``, ``"zvd"`` or ``"ei"``) for one mode (rad/s, zeta)."""
    kind = _checked_kind(kind)
    if kind == "ei":
        return ei(omega, zeta, tolerance)
    return zv_family(omega, zeta, _ZV_ORDER[kind])


def multi_mode_shaper(
    kind: str,
    omegas: Sequence[float],
    zeta: float = 0.0,
    tolerance: float = DEFAULT_EI_TOLERANCE,
) -> Shaper:
    """The convolution of one ``kind`` shaper per frequency in ``omegas`` (rad/s)."""
    if len(omegas) < 1:
        raise ParameterError("multi_mode_shaper needs at least one frequency, got none")
    shaper = design_shaper(kind, omegas[0], zeta, tolerance)
    for omega in omegas[1:]:
        shaper = shaper.convolve(design_shaper(kind, omega, zeta, tolerance))
    return shaper


def first_mode_shaper(
    model: ModalModel,
    kind: str,
    n_modes: int = 1,
    zeta: float = 0.0,
    tolerance: float = DEFAULT_EI_TOLERANCE,
) -> Shaper:
    """A shaper for the first ``n_modes`` flexible modes of a modal model.

    Args:
        model: a :class:`spaceslew.reference.modal.ModalModel` (``omega[0] = 0`` is the rigid mode;
            its modes are undamped, hence ``zeta = 0`` by default).
        kind: ``"zv"``, ``"zvd"`` or ``"ei"``.
        n_modes: flexible modes to cancel (1: the first only; more: convolved).
    """
    omega = np.asarray(model.omega, dtype=float)
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or not 1 <= n_modes < omega.size:
        raise ParameterError(
            f"n_modes must be an integer in 1 .. {omega.size - 1} (the model's flexible "
            f"modes), got {n_modes!r}"
        )
    return multi_mode_shaper(kind, [float(w) for w in omega[1 : n_modes + 1]], zeta, tolerance)


def sensitivity(
    shaper: str,
    omega_design: float,
    omegas: ArrayLike,
    zeta: float = 0.0,
    tolerance: float = DEFAULT_EI_TOLERANCE,
) -> FloatArray:
    """Residual vibration ratio ``V(omega)`` of the ``shaper`` kind designed at ``omega_design``.

    Args:
        shaper: ``"zv"``, ``"zvd"`` or ``"ei"``.
        omega_design: rad/s, the frequency the shaper is designed for.
        omegas: rad/s, the plant's actual natural frequencies (the frequency error is
            ``omegas / omega_design - 1``).
        zeta: damping ratio of design and plant.
        tolerance: EI's vibration tolerance V.
    """
    return design_shaper(shaper, omega_design, zeta, tolerance).residual_vibration(omegas)
