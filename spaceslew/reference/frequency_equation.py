"""Closed-form frequency equation of a rigid hub with clamped beams: an independent check.

The finite elements of :mod:`spaceslew.reference.modal` are checked against the exact antisymmetric
frequencies of the same continuum: a rigid hub (inertia ``I_h``, radius ``r``) with ``n``
identical clamped Euler-Bernoulli beams (``EI``, ``rho``, ``L``), each with a tip point
mass ``m_t``. Only the data container :class:`~spaceslew.reference.modal.HubBeamSystem` is shared.

Derivation
----------
1. Physical deflection ``y(s, t) = (r + s) theta + w`` (``s`` from the root). Since
   ``(r + s) theta`` is linear in ``s``, the beam equation is ``EI y'''' + rho y_tt = 0``.
2. Boundary conditions. Root, clamped to the rim: ``y(0) = r theta``, ``y'(0) = theta``.
   Tip: no moment, ``y''(L) = 0``; the shear accelerates the tip mass,
   ``EI y'''(L) = m_t y_tt(L)``.
3. Hub. Differentiating the angular momentum ``H = I_h theta_t + n int rho (r+s) y_t ds
   + n m_t (r+L) y_t(L)`` and integrating ``int (r+s) y'''' ds`` by parts with step 2
   gives ``I_h theta_tt = u + n EI (y''(0) - r y'''(0))``: each root applies its
   bending moment and the moment of its shear force about the axis.
4. Harmonic motion, ``u = 0``: ``y = Y(s) e^{i omega t}``, ``beta^4 = rho omega^2 / EI``,
   ``lam = beta L``. With the Krylov-Duncan functions (``K_1(0) = 1``, ``K_2'(0) = 1``,
   ``K_3''(0) = 1``, ``K_4'''(0) = 1``), ``Y = Y_0 K_1 + Y_0' K_2 + Y_0'' K_3 +
   Y_0''' K_4``, so the root data ``(Theta, Y_0'', Y_0''')`` are the only unknowns.
   At ``s = L`` these are ``k_1 = (cosh lam + cos lam)/2``, ``k_2 = (sinh + sin)/2``,
   ``k_3 = (cosh - cos)/2``, ``k_4 = (sinh - sin)/2`` times powers of ``L / lam``.
5. Dimensionless numbers: ``J = I_h / (rho L^3)``, ``a = r / L``, ``e = m_t / (rho L)``.
   The hub equation (3) and the two tip conditions (2) are three linear homogeneous
   equations in ``(Theta L, Y_0'' L^2, Y_0''' L^3 / lam)``; after removing a factor
   ``lam^2`` their matrix is

   ``[[J lam^3, n, -n a lam],
   [a lam k_3 + k_4, k_1, k_2],
   [a lam k_2 + k_3 + e lam (a lam k_1 + k_2), k_4 + e lam k_3, k_1 + e lam k_4]]``.
6. Expanding along the first row with ``k_1^2 - k_2 k_4 = (1 + ch c)/2``,
   ``k_1 k_4 - k_2 k_3 = (c sh - ch s)/2``, ``k_1 k_3 - k_2^2 = k_4^2 - k_1 k_3 =
   -sh s / 2``, ``k_4^2 - k_2^2 = -sh s``, ``k_3 k_4 - k_1 k_2 = -(ch s + c sh)/2``,
   ``k_3^2 - k_1^2 = -ch c`` (``ch = cosh lam``, ``c = cos lam``, ...), twice the
   determinant is the frequency equation

   ``F(lam) = J lam^3 [1 + ch c + e lam (c sh - ch s)]
   + n [ch s - c sh + 2 (a + e) lam sh s + a (a + 2 e) lam^2 (ch s + c sh)
   + 2 e a^2 lam^3 ch c] = 0``.
7. Checks. Near ``lam = 0``, ``F = 2 lam^3 I_total / (rho L^3) + O(lam^7)``: the rigid
   mode, with the rigid-body inertia. ``J -> inf``: ``1 + ch c + e lam (c sh - ch s)
   = 0``, the clamped-free beam with a tip mass (``cos lam cosh lam = -1`` without).
   ``J = a = e = 0``: ``ch s - c sh = 0``, i.e. ``tan lam = tanh lam``, the pinned-free
   beam (the massless hub can transmit no moment).
8. Numerics. Every product in ``F`` holds one hyperbolic factor, so ``G = F / cosh lam``
   (written with ``tanh`` and ``sech``) is entire in ``lam`` and grows only
   polynomially: no poles, no overflow. Sign changes of ``G`` on a fine grid bracket
   the roots (adjacent roots are about ``pi`` apart; ``omega`` interlaces with the
   clamped roots), and :func:`scipy.optimize.brentq` polishes them.
   ``omega = (lam / L)^2 sqrt(EI / rho)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from spaceslew.errors import require_int
from spaceslew.params import SpacecraftParams
from spaceslew.reference.modal import HubBeamSystem

FloatArray = NDArray[np.float64]

#: Grid step (dimensionless lam = beta L) of the sign-change scan; roots are ~pi apart.
_SCAN_STEP = math.pi / 256.0
#: Smallest lam scanned: G ~ lam^3 there and its round-off (~1e-16 lam) is still far below.
_SCAN_START = 1e-3
#: brentq absolute tolerance on lam (relative frequency error ~ 2 xtol / lam).
_XTOL = 1e-14


def _as_system(system: SpacecraftParams | HubBeamSystem) -> HubBeamSystem:
    if isinstance(system, SpacecraftParams):
        return HubBeamSystem.from_params(system)
    return system


def frequency_function(system: SpacecraftParams | HubBeamSystem, lam: ArrayLike) -> FloatArray:
    """``G(lam) = F(lam) / cosh(lam)`` of step 8 (dimensionless, pole-free)."""
    system = _as_system(system)
    lam = np.asarray(lam, dtype=float)
    rho_l = system.linear_density * system.appendage_length
    J = system.hub_inertia / (rho_l * system.appendage_length**2)
    a = system.hub_radius / system.appendage_length
    e = system.tip_mass / rho_l
    n = system.n_appendages
    c, s, th, sech = np.cos(lam), np.sin(lam), np.tanh(lam), 1.0 / np.cosh(lam)
    clamped = sech + c + e * lam * (c * th - s)
    coupled = (
        (s - c * th)
        + 2.0 * (a + e) * lam * th * s
        + a * (a + 2.0 * e) * lam**2 * (s + c * th)
        + 2.0 * e * a * a * lam**3 * c
    )
    return J * lam**3 * clamped + n * coupled  # type: ignore[no-any-return]


def antisymmetric_roots(system: SpacecraftParams | HubBeamSystem, n_roots: int) -> FloatArray:
    """The first ``n_roots`` flexible roots ``lam = beta L`` of ``F(lam) = 0`` (step 6)."""
    require_int("n_roots", n_roots, minimum=1)
    upper = (n_roots + 2) * math.pi
    while True:
        grid = np.arange(_SCAN_START, upper, _SCAN_STEP)
        values = frequency_function(system, grid)
        change = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
        if change.size >= n_roots:
            break
        upper *= 2.0
    roots = [
        brentq(lambda x: float(frequency_function(system, x)), grid[i], grid[i + 1], xtol=_XTOL)
        for i in change[:n_roots]
    ]
    return np.array(roots)


def antisymmetric_frequencies_hz(
    system: SpacecraftParams | HubBeamSystem, n_flexible: int
) -> FloatArray:
    """Hz, the first ``n_flexible`` antisymmetric flexible frequencies (rigid mode excluded)."""
    system = _as_system(system)
    lam = antisymmetric_roots(system, n_flexible)
    scale = math.sqrt(system.flexural_rigidity / system.linear_density)
    return (lam / system.appendage_length) ** 2 * scale / (2.0 * math.pi)  # type: ignore[no-any-return]


def cantilever_roots(n: int) -> FloatArray:
    """The first ``n`` roots of ``cos lam cosh lam = -1`` (clamped-free beam): 1.8751, 4.6941, ...

    Solved as ``cos lam + sech lam = 0``; since ``0 < sech < 1`` the k-th root is
    bracketed by ``[(k-1) pi, k pi]``.
    """
    require_int("n", n, minimum=1)

    def f(x: float) -> float:
        return math.cos(x) + 1.0 / math.cosh(x)

    return np.array(
        [brentq(f, (k - 1) * math.pi, k * math.pi, xtol=_XTOL) for k in range(1, n + 1)]
    )


def pinned_free_roots(n: int) -> FloatArray:
    """The first ``n`` non-zero roots of ``tan lam = tanh lam``: 3.9266, 7.0686, ...

    Solved as ``sin lam - cos lam tanh lam = 0``, which changes sign on
    ``[k pi, (k + 1/2) pi]`` (values ``-(-1)^k tanh(k pi)`` and ``(-1)^k``).
    """
    require_int("n", n, minimum=1)

    def f(x: float) -> float:
        return math.sin(x) - math.cos(x) * math.tanh(x)

    return np.array(
        [brentq(f, k * math.pi, (k + 0.5) * math.pi, xtol=_XTOL) for k in range(1, n + 1)]
    )
