"""The hub estimator's state-space model, discretised exactly over whole control periods.

State (``m = 4 + 2 n`` entries, per run), the shared modal description of
:mod:`spaceslew.control.estimator`:

=====================  =============================================================  ==========
index                  state                                                          unit
=====================  =============================================================  ==========
0, 1                   rigid angle ``theta_r = b_0 eta_0`` and its rate                rad, rad/s
2 + 2i, 3 + 2i         flexible mode ``i + 1``: ``eta_{i+1}``, ``eta_dot_{i+1}``        kg^0.5*m, /s
m - 2                  gyro bias ``beta`` (first-order Gauss-Markov, time ``T_b``)    rad/s
m - 1                  clone ``c``: the hub angle at the gyro's previous sample        rad
=====================  =============================================================  ==========

.. math::

    \\ddot\\theta_r = b_0^2 u + w_r, \\qquad
    \\ddot\\eta_k + 2\\zeta_k\\omega_k\\dot\\eta_k + \\omega_k^2\\eta_k = b_k u + w_k, \\qquad
    \\dot\\beta = -\\beta / T_b + w_\\beta, \\qquad \\dot c = 0,

with the hub angle ``theta = theta_r + sum_k b_k eta_k`` (torque and angle collocated) and
``w`` white, of two-sided densities ``q_r, q_k, q_beta`` (:func:`process_densities`). Over
a control period ``h`` with the torque held (zero-order hold), every block is solved in
closed form (:func:`transition`, :func:`torque_response`: the rigid double integrator, each
under-damped oscillator ``omega_d = omega sqrt(1 - zeta^2)``, the Gauss-Markov decay
``exp(-h / T_b)``); the process noise of one period is
``Q_h = int_0^h Phi(s) W Phi(s)^T ds`` by 4-point Gauss-Legendre quadrature of that closed
form (exact to ``O((omega h)^8)``), and over ``g`` periods ``Q_{g+1} = Phi_h Q_g Phi_h^T +
Q_h`` (:func:`transition_tables`). Every array has a leading batch axis (1 when every run
shares the model).
"""

from __future__ import annotations

import numpy as np

__all__ = ["state_size", "torque_response", "transition", "transition_tables"]

#: The 4-point Gauss-Legendre nodes and weights on [0, 1].
_NODES = 0.5 + 0.5 * np.array([-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                               0.8611363115940526])  # fmt: skip
_WEIGHTS = 0.5 * np.array([0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                           0.3478548451374538])  # fmt: skip


def state_size(n_flexible: int) -> int:
    """Entries of the filter's state with ``n_flexible`` modes, the clone included."""
    return 4 + 2 * n_flexible


def _oscillator(omega: np.ndarray, zeta: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """(Phi11, Phi12, Phi21, Phi22) of each under-damped mode over ``h`` s, (B, n) each."""
    wd = omega * np.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * omega * h)
    c, s = np.cos(wd * h), np.sin(wd * h)
    p12 = decay * s / wd
    p11, p22 = decay * c + zeta * omega * p12, decay * c - zeta * omega * p12
    return p11, p12, -(omega**2) * p12, p22


def transition(omega: np.ndarray, zeta: np.ndarray, bias_time: np.ndarray, h: float) -> np.ndarray:
    """(B, m, m): the state transition over ``h`` s (module docstring).

    Args:
        omega: rad/s, (B, n + 1), rigid mode first.
        zeta: 1, (B, n), each flexible mode's damping ratio (< 1).
        bias_time: s, (B,), the bias's correlation time (``inf``: a random constant).
    """
    batch, n = omega.shape[0], omega.shape[1] - 1
    m = state_size(n)
    phi = np.zeros((batch, m, m))
    phi[:, 0, 0] = phi[:, 1, 1] = phi[:, m - 1, m - 1] = 1.0
    phi[:, 0, 1] = h
    phi[:, m - 2, m - 2] = np.exp(-h / bias_time)
    p11, p12, p21, p22 = _oscillator(omega[:, 1:], zeta, h)
    i = 2 + 2 * np.arange(n)
    phi[:, i, i], phi[:, i, i + 1], phi[:, i + 1, i], phi[:, i + 1, i + 1] = p11, p12, p21, p22
    return phi


def torque_response(omega: np.ndarray, gain: np.ndarray, zeta: np.ndarray, h: float) -> np.ndarray:
    """(B, m): the state change over ``h`` s from rest under a unit torque held (1/(N*m))."""
    batch, n = omega.shape[0], omega.shape[1] - 1
    gamma = np.zeros((batch, state_size(n)))
    b0sq = gain[:, 0] ** 2
    gamma[:, 0], gamma[:, 1] = b0sq * h * h / 2.0, b0sq * h
    w = omega[:, 1:]
    p11, p12, _, _ = _oscillator(w, zeta, h)
    gamma[:, 2 : 2 + 2 * n : 2] = gain[:, 1:] * (1.0 - p11) / w**2
    gamma[:, 3 : 3 + 2 * n : 2] = gain[:, 1:] * p12
    return gamma


def _one_period_noise(
    omega: np.ndarray, zeta: np.ndarray, bias_time: np.ndarray, density: np.ndarray, h: float
) -> np.ndarray:
    """(B, m, m): ``int_0^h Phi(s) W Phi(s)^T ds`` with ``W = diag(density)`` (B, m)."""
    total = 0.0
    for node, weight in zip(_NODES, _WEIGHTS, strict=True):
        phi = transition(omega, zeta, bias_time, node * h)
        total = total + weight * h * np.einsum("bij,bj,bkj->bik", phi, density, phi)
    return total  # type: ignore[return-value]


def transition_tables(
    omega: np.ndarray,
    zeta: np.ndarray,
    bias_time: np.ndarray,
    density: np.ndarray,
    h: float,
    periods: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q), each (periods + 1, B, m, m): the transition and the process noise over
    ``g = 0 .. periods`` control periods of ``h`` s (``density``: (B, m), the white
    densities of the state's derivatives, module docstring)."""
    phi1 = transition(omega, zeta, bias_time, h)
    q1 = _one_period_noise(omega, zeta, bias_time, density, h)
    batch, m = phi1.shape[0], phi1.shape[1]
    phi = np.empty((periods + 1, batch, m, m))
    q = np.empty_like(phi)
    phi[0], q[0] = np.eye(m), 0.0
    for g in range(periods):
        phi[g + 1] = phi1 @ phi[g]
        q[g + 1] = phi1 @ q[g] @ np.swapaxes(phi1, 1, 2) + q1
    return phi, q
