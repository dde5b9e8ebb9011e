"""Exact response of damped modes to a torque held over each control period, many runs.

Each mode ``k`` of a modal model (rigid ``omega_0 = 0`` included) with hub gain ``b_k``
obeys ``eta_k'' + 2 zeta_k omega_k eta_k' + omega_k^2 eta_k = b_k u(t)``; from rest,
``eta_k = b_k x_k`` with the unit response

.. math:: \\ddot x + 2\\zeta\\omega\\dot x + \\omega^2 x = u(t), \\qquad x(0) = \\dot x(0) = 0,

and the hub angle is ``theta = sum_k b_k eta_k = sum_k b_k^2 x_k``. Over an interval of
length ``tau`` with ``u`` constant (``a = zeta omega``, ``omega_d = omega sqrt(1 - zeta^2)``,
``e = exp(-a tau)``, ``c, s = cos, sin(omega_d tau)``):

.. math::

    x(\\tau) = x_0 h_1 + v_0 h_2 + u\\,\\frac{1 - h_1}{\\omega^2}, \\quad
    v(\\tau) = -x_0 \\omega^2 h_2 + v_0 g_2 + u h_2, \\quad
    h_1 = e(c + \\tfrac{a}{\\omega_d}s),\\ h_2 = \\tfrac{e s}{\\omega_d},\\
    g_2 = e(c - \\tfrac{a}{\\omega_d}s),

with ``1 - h_1 = -expm1(-a tau) + 2 e sin^2(omega_d tau / 2) - e (a / omega_d) s``
(no cancellation at small ``omega tau``) and, for the rigid mode, ``h_1 = g_2 = 1``,
``h_2 = tau``, ``(1 - h_1) / omega^2 -> tau^2 / 2``. The torque is cut into the longest
intervals over which it is constant in every run (one for a constant bang), the state is
carried across them exactly, and each sample is evaluated from the start of its own.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.errors import ParameterError

FloatArray = NDArray[np.float64]

__all__ = ["held_segments", "unit_response"]


def held_segments(torque: FloatArray, control_dt: float) -> tuple[FloatArray, FloatArray]:
    """``(starts, values)``: s, the instants at which the held torque ``(m_steps, nsim)``
    changes in some run (the first is 0), and N*m, ``(n_segments, nsim)``, its value from
    each; the last segment ends at ``m_steps control_dt``."""
    change = np.any(torque[1:] != torque[:-1], axis=1)
    first = np.concatenate([[0], 1 + np.flatnonzero(change)])
    return first * control_dt, torque[first]


def unit_response(
    omega: FloatArray,
    zeta: FloatArray,
    torque: FloatArray,
    control_dt: float,
    t: FloatArray,
    initial_rate: FloatArray | None = None,
    rate: bool = True,
) -> tuple[FloatArray, FloatArray | None]:
    """``(x, v)``, ``(nsim, m, n)``: each mode's unit response (module docstring) and its
    rate at the ``m`` instants ``t`` (s, in ``[0, m_steps control_dt]``; ``rate`` False:
    ``v`` is None, not computed).

    Args:
        omega: rad/s, ``(nsim, n)`` (0 for a rigid mode).
        zeta: 1, ``(nsim, n)`` (ignored for rigid modes), ``|zeta| < 1``.
        torque: N*m, ``(m_steps, nsim)``, held over each control period.
        control_dt: s.
        t: s, ``(m,)``.
        initial_rate: ``(nsim, n)`` initial ``x'`` of each mode (None: at rest).
    """
    starts, values = held_segments(torque, control_dt)
    end = torque.shape[0] * control_dt
    if t.size and (t[0] < 0.0 or t[-1] > end * (1.0 + 1e-12)):
        raise ParameterError(
            f"sample instants must lie in [0, {end!r}] s, got {t[0]!r}..{t[-1]!r}"
        )
    x = np.zeros(omega.shape)
    v = np.zeros(omega.shape) if initial_rate is None else np.array(initial_rate, dtype=float)
    x_start, v_start = [], []
    bounds = np.append(starts, end)
    for j in range(starts.size):
        x_start.append(x)
        v_start.append(v)
        x, v = _advance(omega, zeta, x, v, values[j][:, None], bounds[j + 1] - bounds[j])
    segment = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, starts.size - 1)
    tau = (t - starts[segment])[None, :, None]
    u = values[segment].T[:, :, None]
    if starts.size == 1 and initial_rate is None:  # one held value from rest
        x0 = v0 = None
    else:
        x0 = np.stack(x_start, axis=1)[:, segment]
        v0 = np.stack(v_start, axis=1)[:, segment]
    return _advance(omega[:, None, :], zeta[:, None, :], x0, v0, u, tau, rate)


def _advance(
    omega: FloatArray,
    zeta: FloatArray,
    x: FloatArray | None,
    v: FloatArray | None,
    u: FloatArray,
    tau: object,
    rate: bool = True,
) -> tuple[FloatArray, Any]:
    """The state ``(x, v)`` after ``tau`` s of the constant ``u`` (module docstring);
    ``x`` and ``v`` None: from rest; ``rate`` False: ``v`` is not computed (None)."""
    x = np.zeros(np.shape(u)) if x is None and v is not None else x
    v = np.zeros(np.shape(u)) if v is None and x is not None else v
    rigid = omega == 0.0
    if not np.any(rigid):
        return _advance_flexible(omega, zeta, x, v, u, tau, rate)
    flexible = _advance_flexible(np.where(rigid, 1.0, omega), zeta, x, v, u, tau, True)
    x0 = 0.0 if x is None else x
    v0 = 0.0 if v is None else v
    coast = x0 + v0 * tau + u * (0.5 * tau * tau), v0 + u * tau
    x_new = np.where(rigid, coast[0], flexible[0])
    return x_new, np.where(rigid, coast[1], flexible[1]) if rate else None


def _advance_flexible(
    omega: FloatArray,
    zeta: FloatArray,
    x: FloatArray | None,
    v: FloatArray | None,
    u: FloatArray,
    tau: object,
    rate: bool,
) -> tuple[FloatArray, Any]:
    """:func:`_advance` of modes with ``omega > 0``."""
    a = zeta * omega
    wd = omega * np.sqrt(1.0 - zeta * zeta)
    em1 = np.expm1(-a * tau)
    e = 1.0 + em1
    half = 0.5 * wd * tau
    sh, ch = np.sin(half), np.cos(half)
    sh2 = sh * sh
    es_wd = 2.0 * e * sh * ch / wd  # h_2
    a_es_wd = a * es_wd
    x_new = u * ((2.0 * e * sh2 - em1 - a_es_wd) / (omega * omega))  # (1 - h_1) / omega^2
    v_new = u * es_wd if rate else None
    if x is not None:
        ec = e * (1.0 - 2.0 * sh2)
        x_new = x_new + x * (ec + a_es_wd) + v * es_wd
        if rate:
            v_new = v_new - x * (omega * omega) * es_wd + v * (ec - a_es_wd)
    return x_new, v_new
