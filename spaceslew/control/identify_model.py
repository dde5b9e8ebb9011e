"""The identification's hub-angle model and its Jacobian, batched over runs.

The fit vector is ``q = (ln I_h, ln EI, ln rho, zeta, theta_0)`` (logs: relative steps,
positive values). For each run the model is

.. math::

    \\theta(t) = \\theta_0 + \\dot\\theta_0 t + \\frac{X_0(t)}{I_{total}}
        + \\sum_{k=1}^{n} g_k\\, x_k(t; \\omega_k, \\zeta), \\qquad g_k = b_k^2,

``X_0`` the rigid unit response (the torque's double integral) and ``x_k`` the damped
unit responses (:mod:`spaceslew.control.held_response`); ``omega_k`` and ``b_k`` are the
modes of :mod:`spaceslew.control.beam_family`.

Jacobian. ``theta_0`` enters linearly; ``EI`` only through ``omega_k ~ sqrt(EI)``
(``d ln omega_k / d ln EI = 1/2``). ``ln I_h`` and ``ln rho`` enter through
``I_total`` and the eigenpairs ``(mu_k, phi_k)`` of ``C`` (``omega_k^2 = EI / mu_k``,
``g_k = (w . phi_k)^2 / (mu_k I_total^2)``), by first-order perturbation theory on the
whole spectrum:

.. math::

    \\partial\\mu_k = \\phi_k^T \\partial C \\phi_k, \\qquad
    w \\cdot \\partial\\phi_k = \\sum_{j \\ne k}
        \\frac{(w\\cdot\\phi_j)\\,\\phi_j^T \\partial C \\phi_k}{\\mu_k - \\mu_j},

    \\partial \\ln g_k = 2\\,\\frac{\\partial w\\cdot\\phi_k + w \\cdot \\partial\\phi_k}
        {w\\cdot\\phi_k} - \\frac{\\partial\\mu_k}{\\mu_k}
        - 2\\frac{\\partial I_{total}}{I_{total}},

with ``dC/d ln I_h = I_h w w^T / I^2`` and ``dC/d ln rho = rho [A_rho - (a w^T + w a^T) / I
+ I_rho w w^T / I^2]`` (``a = dw/drho``, ``I_rho = dI/drho``). The responses' own
derivatives in ``omega_k`` and ``zeta`` are forward differences (steps
:data:`LOG_OMEGA_STEP`, :data:`ZETA_STEP`: about 1e-8 relative error, far below what the
fit resolves). ``tests/test_identify.py`` checks the
whole Jacobian against finite differences of the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.beam_family import BeamFamily
from spaceslew.control.held_response import unit_response

FloatArray = NDArray[np.float64]

__all__ = ["HubAngleModel", "ModelPoint"]

#: Forward-difference steps of the responses in ln omega and in zeta (about the square
#: root of the round-off: derivatives good to about 1e-8 relative).
LOG_OMEGA_STEP = 1e-8
ZETA_STEP = 1e-8
#: Columns of the fit vector.
N_PARAMETERS = 5


@dataclass(frozen=True)
class ModelPoint:
    """The model of ``k`` runs at one ``q``: ``angle`` rad ``(k, m)``, its Jacobian
    ``(k, m, 5)``, the flexible ``omega`` rad/s ``(k, n)`` and ``d ln omega / dq``
    ``(k, n, 5)``, the total inertia kg*m^2 ``(k,)`` and ``truncation``, rad ``(k,)``, a
    bound on the hub angle of the modes left out (:meth:`HubAngleModel.evaluate`)."""

    angle: FloatArray
    jacobian: FloatArray
    omega: FloatArray
    d_log_omega: FloatArray
    total_inertia: FloatArray
    truncation: FloatArray


class HubAngleModel:
    """The hub angle of the runs of one identification (module docstring).

    Args:
        family: the geometry's modes.
        t: s, ``(m,)`` sample instants.
        torque: N*m, ``(m_steps, nsim)`` held torque.
        control_dt: s.
        initial_rate: rad/s, ``(nsim,)`` rigid rate at ``t = 0``.
        n_modes: flexible modes.
        damping_exponent: ``e`` of the modes' damping ratios ``zeta_k = zeta (omega_k /
            omega_1)^e`` (``zeta`` the fitted one, mode 1's): 0, one ratio for all; 1,
            stiffness-proportional.
    """

    def __init__(
        self,
        family: BeamFamily,
        t: FloatArray,
        torque: FloatArray,
        control_dt: float,
        initial_rate: FloatArray,
        n_modes: int,
        damping_exponent: float = 0.0,
    ) -> None:
        self.family, self.t, self.torque, self.control_dt = family, t, torque, control_dt
        self.n_modes = n_modes
        self.damping_exponent = damping_exponent
        rigid, _ = unit_response(
            np.zeros((torque.shape[1], 1)), np.zeros((torque.shape[1], 1)), torque, control_dt, t
        )
        self.rigid = rigid[:, :, 0]  # (nsim, m), the torque's double integral
        jumps = np.abs(np.diff(torque, axis=0, prepend=0.0))
        self.variation = np.sum(jumps, axis=0)  # N*m, the torque's total variation from 0
        self.coast = initial_rate[:, None] * t[None, :]

    def evaluate(self, q: FloatArray, runs: FloatArray) -> ModelPoint:
        """The model of runs ``runs`` (indices) at their ``q`` ``(k, 5)``.

        The truncation bound: a held-torque step ``du`` moves a mode's unit response by at
        most ``2 |du| / omega^2`` (``zeta >= 0``), so the modes of the element model left
        out move the hub by at most ``TV(u) sum_{k > n} 2 g_k / omega_k^2`` (``TV`` the
        torque's total variation from rest; the continuum's higher modes add less still).
        """
        hub, ei, rho = np.exp(q[:, 0]), np.exp(q[:, 1]), np.exp(q[:, 2])
        zeta, offset = q[:, 3], q[:, 4]
        n = self.n_modes
        mu, phi, w, inertia = self.family.spectrum(hub, rho)
        beta = np.einsum("kj,kjm->km", w, phi)  # w . phi_j, every mode
        d_log_mu, d_log_g = self._spectral_derivatives(hub, rho, mu, phi, w, beta, inertia)
        omega = np.sqrt(ei[:, None] / mu[:, :n])
        g_all = beta**2 / (mu * inertia[:, None] ** 2)
        g = g_all[:, :n]
        truncation = self.variation[runs] * 2.0 * np.sum(g_all[:, n:] * mu[:, n:], axis=1) / ei
        torque = self.torque[:, runs]
        ratio = (omega / omega[:, :1]) ** self.damping_exponent  # zeta_k / zeta
        zetas = zeta[:, None] * ratio
        x = self._responses(omega, zetas, torque)
        dx_log_omega = self._responses(omega * math.exp(LOG_OMEGA_STEP), zetas, torque) - x
        dx_log_omega /= LOG_OMEGA_STEP
        dx_zetas = (self._responses(omega, zetas + ZETA_STEP, torque) - x) / ZETA_STEP
        rigid = self.rigid[runs]
        angle = offset[:, None] + self.coast[runs] + rigid / inertia[:, None]
        angle = angle + np.einsum("kn,kmn->km", g, x)
        d_log_omega = np.zeros((q.shape[0], n, N_PARAMETERS))
        d_log_omega[:, :, [0, 2]] = -0.5 * d_log_mu
        d_log_omega[:, :, 1] = 0.5
        gx = g[:, None, :] * x  # (k, m, n)
        g_dx = g[:, None, :] * dx_log_omega
        J = np.einsum("kmn,knp->kmp", g_dx, d_log_omega)
        J[:, :, [0, 2]] += np.einsum("kmn,knp->kmp", gx, d_log_g)
        d_inertia = np.stack([hub, rho * self.family.inertia_per_density], axis=1)
        J[:, :, [0, 2]] -= (rigid / inertia[:, None] ** 2)[:, :, None] * d_inertia[:, None, :]
        J[:, :, 3] = np.einsum("kn,kmn->km", g * ratio, dx_zetas)
        if self.damping_exponent:  # zeta_k also moves with omega_k / omega_1
            d_log_ratio = self.damping_exponent * (d_log_omega - d_log_omega[:, :1])
            J += np.einsum("kmn,knp->kmp", (g * zetas)[:, None, :] * dx_zetas, d_log_ratio)
        J[:, :, 4] = 1.0
        return ModelPoint(angle, J, omega, d_log_omega, inertia, truncation)

    def _responses(self, omega: FloatArray, zeta: FloatArray, torque: FloatArray) -> FloatArray:
        return unit_response(omega, zeta, torque, self.control_dt, self.t, rate=False)[0]

    def _spectral_derivatives(
        self,
        hub: FloatArray,
        rho: FloatArray,
        mu: FloatArray,
        phi: FloatArray,
        w: FloatArray,
        beta: FloatArray,
        inertia: FloatArray,
    ) -> tuple[FloatArray, FloatArray]:
        """``d ln mu_k`` and ``d ln g_k`` of the kept modes in ``(ln I_h, ln rho)``:
        ``(k, n, 2)`` each (module docstring)."""
        n, family = self.n_modes, self.family
        kept = phi[:, :, :n]
        alpha = np.einsum("j,kjm->km", family.density_coupling, phi)  # a . phi_j
        i2 = inertia[:, None, None] ** 2
        outer = beta[:, :, None] * beta[:, None, :n]  # (w.phi_j)(w.phi_k), (k, n_w, n)
        P_hub = hub[:, None, None] * outer / i2
        mass = np.swapaxes(phi, 1, 2) @ (family.density_mass @ kept)
        cross = alpha[:, :, None] * beta[:, None, :n] + beta[:, :, None] * alpha[:, None, :n]
        P_rho = rho[:, None, None] * (
            mass - cross / inertia[:, None, None] + family.inertia_per_density * outer / i2
        )
        gap = mu[:, None, :n] - mu[:, :, None]  # mu_k - mu_j, (k, n_w, n)
        index = np.arange(n)
        gap[:, index, index] = np.inf
        d_log_mu, d_log_g = [], []
        d_w_phi = (np.zeros_like(alpha[:, :n]), rho[:, None] * alpha[:, :n])
        d_log_inertia = (hub / inertia, rho * family.inertia_per_density / inertia)
        for P, dw, dI in zip((P_hub, P_rho), d_w_phi, d_log_inertia, strict=True):
            dmu = P[:, index, index]
            w_dphi = np.einsum("kj,kjn->kn", beta, P / gap)
            d_log_mu.append(dmu / mu[:, :n])
            d_log_g.append(2.0 * (dw + w_dphi) / beta[:, :n] - dmu / mu[:, :n] - 2.0 * dI[:, None])
        return np.stack(d_log_mu, axis=-1), np.stack(d_log_g, axis=-1)
