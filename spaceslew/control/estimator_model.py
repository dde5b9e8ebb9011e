"""The hub estimator's model: the state space, discretised exactly over whole control
periods, its measurement rows and its noise (derived in :mod:`spaceslew.control.estimator`).

State (``m = 4 + 2 n`` entries, per run), the shared modal description of
:mod:`spaceslew.control.estimator`:

===============  ==================================================================  ============
index            state                                                               unit
===============  ==================================================================  ============
0, 1             rigid angle ``theta_r = b_0 eta_0`` and its rate                     rad, rad/s
2 + 2i, 3 + 2i   flexible mode ``i + 1``: ``eta_{i+1}``, ``eta_dot_{i+1}``             kg^0.5*m(/s)
m - 2            gyro bias ``beta`` (first-order Gauss-Markov, time ``T_b``)         rad/s
m - 1            clone ``c``: the hub angle at the gyro's previous sample             rad
===============  ==================================================================  ============

.. math::

    \\ddot\\theta_r = b_0^2 u + w_r, \\qquad
    \\ddot\\eta_k + 2\\zeta_k\\omega_k\\dot\\eta_k + \\omega_k^2\\eta_k = b_k u + w_k, \\qquad
    \\dot\\beta = -\\beta / T_b + w_\\beta, \\qquad \\dot c = 0,

with the hub angle ``theta = theta_r + sum_k b_k eta_k`` (torque and angle collocated) and
``w`` white, of two-sided densities ``q_r, q_k, q_beta`` (:func:`filter_model`). Over
a control period ``h`` with the torque held (zero-order hold), every block is solved in
closed form (:func:`transition`, :func:`torque_response`: the rigid double integrator, each
under-damped oscillator ``omega_d = omega sqrt(1 - zeta^2)``, the Gauss-Markov decay
``exp(-h / T_b)``); the process noise of one period is
``Q_h = int_0^h Phi(s) W Phi(s)^T ds`` by 4-point Gauss-Legendre quadrature of that closed
form (exact to ``O((omega h)^8)``), and over ``g`` periods ``Q_{g+1} = Phi_h Q_g Phi_h^T +
Q_h`` (:func:`transition_tables`). The densities that scale with the torque (the
model's gain error) are tabulated per unit torque squared, and an interval's are scaled
by its mean squared commanded torque. Every array has a leading batch axis (1 when every
run shares the model).

Noise the model adds to the sensors' own (:mod:`spaceslew.control.sensor_channels`;
``T_s`` the gyro's sample period, the control period for ideal sensors):

* Truncated modes (the design model's modes above ``n``, when given): a step ``Delta u_j``
  of the commanded torque rings mode ``k`` on the hub with angle amplitude ``|Delta u_j|
  b_k^2 / omega_k^2`` and rate amplitude ``|Delta u_j| b_k^2 / omega_k``; undamped (the
  design knows no damping) and of unrelated phases, the rings add in power: variance
  ``S sum_k (b_k^2 / omega_k^2)^2`` on the attitude (plus the static deflection under
  the torque held, ``u^2`` in place of ``S``) and ``S sum_k (b_k^2 / omega_k |sinc(omega_k
  T_s / 2)|)^2`` on the gyro (its interval mean attenuates a sinusoid by the sinc; 1 for
  ideal sensors), ``S = sum_j Delta u_j^2 / 2`` over the torque commanded so far: white
  measurement noise growing with the manoeuvre. The estimate is of the modelled hub
  motion (rigid and ``n`` modes): the truncated modes' own motion, bounded by those
  amplitudes, is left out of it and of its covariance.
* Model error, a stated relative error ``epsilon`` (``model_error``) of the modal gains
  ``b_k^2`` and frequencies, as accelerations the model misses: ``epsilon b_0^2 u`` on the
  rigid mode and ``epsilon b_k u`` on mode ``k`` (the gain error, under the torque ``u``
  commanded) and ``2 epsilon omega_k^2 eta_k`` (the frequency error, from ``omega^2 (1 +
  epsilon)^2``, on the mode's deflection). An acceleration error ``a`` that the
  measurements correct every sample is modelled as white noise of density ``a^2 T_s``
  (the velocity error it makes over one sample, ``a T_s``, has the variance of that
  noise's): ``q_r = (epsilon b_0^2)^2 T_s u^2``, ``q_k = epsilon^2 T_s (b_k^2 u^2 + 4
  omega_k^4 eta_k^2)``, with an interval's mean squared commanded torque for ``u^2`` and
  the mode's estimated ``eta_k^2`` plus its variance. The design estimator states
  ``epsilon = 0`` (:data:`DEFAULT_MODEL_ERROR`): on the design plant its model is exact
  but for the truncated modes above, and with that the filter is consistent
  (``docs/estimator.md``); a law flying a plant it knows less well states its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.errors import ParameterError

__all__ = [
    "FilterModel",
    "batched",
    "congruence",
    "filter_model",
    "start_prior",
    "state_size",
    "torque_response",
    "transition",
    "transition_tables",
]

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


def batched(value: Any, width: int | None = None) -> np.ndarray:
    """``value`` as a float array with a leading run axis (1 when shared): a number
    repeated ``width`` times, a ``(k,)`` row, or ``(nsim, k)`` as given."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0 and width is not None:
        array = np.full(width, float(array))
    return array[None, :] if array.ndim == 1 else array


@dataclass(frozen=True)
class FilterModel:
    """Everything the filter computes with, per run (leading axis B: 1 or nsim).

    Attributes:
        n_flexible: flexible modes ``n``; the state has ``m = 4 + 2 n`` entries.
        omega, gain, zeta: the model arrays, (B, n+1), (B, n+1), (B, n).
        phi: (periods + 1, B, m, m), the transition over ``g`` control periods.
        q_parts: (2 + n, periods + 1, B, m, m), the process noise over ``g`` periods in
            parts, to be weighted by: 1 (the bias drift), the mean squared torque
            ((N*m)^2: the gain error), and each mode's mean squared deflection
            ((kg^0.5*m)^2: its frequency error).
        gamma: (B, m), one period's state change per N*m held.
        angle_row, rate_row, gyro_row: (B, m), the hub angle, the hub rate and the gyro.
        r_attitude, r_gyro: (B,), the measurement variances, rad^2 and (rad/s)^2.
        ringing: (B, 2), the truncated modes' variance on the attitude and on the gyro per
            (N*m)^2 of ringing torque power (rad^2, (rad/s)^2 per (N*m)^2).
    """

    n_flexible: int
    omega: np.ndarray
    gain: np.ndarray
    zeta: np.ndarray
    phi: np.ndarray
    q_parts: np.ndarray
    gamma: np.ndarray
    angle_row: np.ndarray
    rate_row: np.ndarray
    gyro_row: np.ndarray
    r_attitude: np.ndarray
    r_gyro: np.ndarray
    ringing: np.ndarray

    @property
    def m(self) -> int:
        return state_size(self.n_flexible)


def _checked_model(omega: Any, gain: Any, zeta: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w, b = batched(omega), batched(gain)
    if w.ndim != 2 or b.ndim != 2 or w.shape[1] != b.shape[1] or w.shape[1] < 1:
        raise ParameterError(
            f"omega and gain must be (n+1,) or (nsim, n+1) alike, got {w.shape}, {b.shape}"
        )
    if not (np.all(w[:, 0] == 0.0) and np.all(w[:, 1:] > 0.0) and np.all(np.isfinite(b))):
        raise ParameterError(
            f"omega must be 0 (rigid) then > 0 rad/s and gain finite, got {omega!r}, {gain!r}"
        )
    if w.shape[0] != b.shape[0] and 1 not in (w.shape[0], b.shape[0]):
        raise ParameterError(f"omega and gain have {w.shape[0]} and {b.shape[0]} runs")
    n = w.shape[1] - 1
    z = batched(zeta, n)
    if z.ndim != 2 or z.shape[1] != n or np.any((z < 0.0) | (z >= 1.0)):
        raise ParameterError(f"zeta must be {n} damping ratio(s) in [0, 1), got {zeta!r}")
    return w, b, z


def _densities(
    omega: np.ndarray, gain: np.ndarray, channels: Any, model_error: float, m: int
) -> list[np.ndarray]:
    """The white densities of the state's derivatives in parts, (B, m) each
    (:attr:`FilterModel.q_parts`; :mod:`spaceslew.control.estimator`: the bias drift
    ``2 sigma_bi^2 / T_c``; the gain error ``epsilon b^2 u``; the frequency error ``2
    epsilon omega_k^2 eta_k``), each as ``a^2 T_s`` per unit weight."""
    batch, n = gain.shape[0], gain.shape[1] - 1
    ts = channels.gyro_period
    drift, torque = np.zeros((batch, m)), np.zeros((batch, m))
    finite = np.isfinite(channels.bias_time)
    tc = np.where(finite, channels.bias_time, 1.0)
    drift[:, m - 2] = np.where(finite, 2.0 * channels.drift_sigma**2 / tc, 0.0)
    torque[:, 1] = (model_error * gain[:, 0] ** 2) ** 2 * ts
    torque[:, 3 : m - 2 : 2] = (model_error * gain[:, 1:]) ** 2 * ts[:, None]
    modes = []
    for k in range(n):
        mode = np.zeros((batch, m))
        mode[:, 3 + 2 * k] = (2.0 * model_error * omega[:, 1 + k] ** 2) ** 2 * ts
        modes.append(mode)
    return [drift, torque, *modes]


def _ringing(truncated: Any, channels: Any, batch: int) -> np.ndarray:
    """(B, 2): ``sum_k (b_k^2 / omega_k^2)^2`` (rad^2 per (N*m)^2, the attitude) and
    ``sum_k (b_k^2 / omega_k |sinc(omega_k T_s / 2)|)^2`` ((rad/s)^2 per (N*m)^2, the
    gyro; the sinc is 1 for ideal sensors) of the truncated modes."""
    if truncated is None:
        return np.zeros((batch, 2))
    w, b = (batched(v) for v in truncated)
    ts = channels.gyro_period[:, None]
    attenuation = np.where(
        channels.integrating[:, None], np.abs(np.sinc(w * ts / (2.0 * np.pi))), 1.0
    )
    angle = np.sum((b**2 / w**2) ** 2, axis=-1)
    rate = np.sum((b**2 / w * attenuation) ** 2, axis=-1)
    return np.stack(np.broadcast_arrays(angle, rate), axis=-1) * np.ones((batch, 1))


def _rows(gain: np.ndarray, channels: Any, m: int) -> tuple[np.ndarray, ...]:
    """(B, m) each: the hub angle, the hub rate and the gyro's measurement rows."""
    batch = gain.shape[0]
    angle, rate = np.zeros((batch, m)), np.zeros((batch, m))
    angle[:, 0], rate[:, 1] = 1.0, 1.0
    angle[:, 2 : m - 2 : 2] = gain[:, 1:]
    rate[:, 3 : m - 2 : 2] = gain[:, 1:]
    mean_rate = (angle - np.eye(m)[m - 1]) / channels.gyro_period[:, None]
    gyro = np.where(channels.integrating[:, None], mean_rate, rate) + np.eye(m)[m - 2]
    return angle, rate, gyro


def filter_model(
    omega: Any,
    gain: Any,
    zeta: Any,
    channels: Any,
    max_torque: Any,
    periods: int,
    truncated: Any = None,
    model_error: float = 0.0,
    floors: tuple[float, float] = (0.0, 0.0),
) -> FilterModel:
    """The :class:`FilterModel` of the model arrays on ``channels``
    (:class:`~spaceslew.control.estimator.Channels`), tabulated over ``0 .. periods``
    control periods; ``floors`` (rad, rad/s) are added to the measurement sigmas.

    Raises:
        ParameterError: model arrays of the wrong shape or values, or batches that differ.
    """
    w, b, z = _checked_model(omega, gain, zeta)
    u0 = np.asarray(max_torque, dtype=float).reshape(-1)
    sizes = {w.shape[0], b.shape[0], z.shape[0], channels.gyro_period.shape[0], u0.size} - {1}
    if len(sizes) > 1:
        raise ParameterError(f"the model, sensors and u0 have different run counts {sizes}")
    batch, n = max(sizes | {1}), w.shape[1] - 1
    m = state_size(n)
    w, b, z = (np.broadcast_to(v, (batch, v.shape[1])).copy() for v in (w, b, z))
    ch = _Broadcast(channels, batch)
    u0 = np.broadcast_to(u0, (batch,))
    tables = [
        transition_tables(w, z, ch.bias_time, density, ch.control_dt, periods)
        for density in _densities(w, b, ch, model_error, m)
    ]
    phi, q_parts = tables[0][0], np.stack([q for _, q in tables])
    r_a = ch.attitude_sigma**2 + floors[0] ** 2
    r_g = ch.gyro_sigma**2 + floors[1] ** 2
    return FilterModel(
        n, w, b, z, phi, q_parts, torque_response(w, b, z, ch.control_dt),
        *_rows(b, ch, m), np.broadcast_to(r_a, (batch,)).copy(),
        np.broadcast_to(r_g, (batch,)).copy(), _ringing(truncated, ch, batch),
    )  # fmt: skip


class _Broadcast:
    """The channel arrays a model reads, broadcast to ``batch`` runs."""

    def __init__(self, channels: Any, batch: int) -> None:
        def full(v: np.ndarray) -> np.ndarray:
            return np.broadcast_to(v, (batch,))

        self.control_dt = channels.control_dt
        self.gyro_period, self.integrating = full(channels.gyro_period), full(channels.integrating)
        self.bias_time, self.drift_sigma = full(channels.bias_time), full(channels.drift_sigma)
        self.attitude_sigma, self.gyro_sigma = (
            full(channels.attitude.sigma),
            full(channels.gyro.sigma),
        )


def congruence(p: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """``phi p phi^T`` of every (m, m) ``p`` of a stack (r, m, m), one ``phi``, as two
    matrix products of the stacked rows."""
    r, m, _ = p.shape
    right = (p.reshape(r * m, m) @ phi.T).reshape(r, m, m)  # p phi^T
    return (np.swapaxes(right, 1, 2).reshape(r * m, m) @ phi.T).reshape(r, m, m).swapaxes(1, 2)


def start_prior(
    gain: np.ndarray,
    omega: np.ndarray,
    r_attitude: np.ndarray,
    r_gyro: np.ndarray,
    bias_var: np.ndarray,
    angle: np.ndarray,
    rate: np.ndarray,
    rest_sigma: float | None,
) -> tuple[np.ndarray, np.ndarray]:
    """(r, m) and (r, m, m): the state and covariance at the first samples' instant of
    ``r`` runs (the model's rows of them, ``r_*`` and ``bias_var`` their variances), from
    their attitude ``angle`` (rad): ``theta_r = a - sum b eta - v_a``; the modes at rest
    with a hub-angle 1-sigma of the attitude noise; the rate 0 with 1-sigma
    ``rest_sigma`` (rad/s) when taken at rest, else the gyro's ``rate`` (the rigid
    coast): ``theta_r_dot = g - sum b eta_dot - beta - v_g``. The clone is left 0."""
    m, n = state_size(gain.shape[1] - 1), gain.shape[1] - 1
    b, w = gain[:, 1:], omega[:, 1:]
    s_eta = np.sqrt(r_attitude)[:, None] / np.where(b != 0.0, np.abs(b), 1.0)
    s_rate = w * s_eta
    x, p = np.zeros((angle.size, m)), np.zeros((angle.size, m, m))
    i = 2 + 2 * np.arange(n)
    p[:, i, i], p[:, i + 1, i + 1], p[:, m - 2, m - 2] = s_eta**2, s_rate**2, bias_var
    x[:, 0] = angle
    p[:, 0, 0] = r_attitude + np.sum(b**2 * s_eta**2, axis=1)
    p[:, 0, i] = p[:, i, 0] = -b * s_eta**2
    if rest_sigma is not None:
        p[:, 1, 1] = rest_sigma**2
        return x, p
    x[:, 1] = rate
    p[:, 1, 1] = r_gyro + np.sum(b**2 * s_rate**2, axis=1) + bias_var
    p[:, 1, i + 1] = p[:, i + 1, 1] = -b * s_rate**2
    p[:, 1, m - 2] = p[:, m - 2, 1] = -bias_var
    return x, p
