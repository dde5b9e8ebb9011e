"""The hub-only state estimator: a discrete Kalman filter on the design modal model.

Interface, as agreed with the laws that use it, and where it differs: the constructor
takes the model arrays, ``channels_of(sensors, control_dt)`` (defined in
:mod:`spaceslew.control.sensor_channels`, re-exported here) and also ``max_torque`` (u0,
N*m: it scales the truncated modes' and the model error's noise); ``estimate`` is a
property; a law builder is called ``builder(design, settings, control_dt, sensors)`` (the
flown :class:`~spaceslew.params.hardware.SensorParams`, one or one per run).

==============  ======================================================================  ==========
input           each control step: the held attitude and gyro values the law reads      rad, rad/s
                (:mod:`spaceslew.sim.sensors`) and the torque it commanded over the
                step before                                                             N*m
output          the hub angle and rate now (``estimate``), the state mean and            rad, rad/s
                covariance (:attr:`HubEstimator.mean`, :attr:`HubEstimator.covariance`)
==============  ======================================================================  ==========

Model. The shared modal description (rigid mode first; ``omega`` rad/s, ``gain`` the modal
input/output gains ``b_k`` 1/(kg^0.5*m), ``zeta`` the flexible modes' damping ratios) and
the state ``[theta_r, theta_r_dot, eta_1, eta_dot_1, ..., eta_n, eta_dot_n, beta]`` (rad,
rad/s, kg^0.5*m, kg^0.5*m/s, rad/s: ``theta_r = b_0 eta_0``, hub angle ``theta = theta_r +
sum b_k eta_k``, ``beta`` the gyro bias), plus inside the filter a clone of the hub angle
at the gyro's previous sample (:mod:`spaceslew.control.estimator_model`, exact
discretisation). :attr:`HubEstimator.mean` and :attr:`HubEstimator.covariance` are in
that order (``m = 3 + 2 n``), and :meth:`HubEstimator.reinitialise` takes it.

Measurements, as the sensors make them. Sample ``j`` of a channel is taken at ``t_j = j
T_s`` and read from ``t_j + d T_s``:

* attitude ``a_j = theta(t_j) + v_a``;
* gyro ``g_j = (theta(t_j) - theta(t_{j-1})) / T_s + beta + v_g``: the interval's mean
  rate is a difference of hub angles, exact with the clone (``(theta - c) / T_s``); with
  ideal sensors (bypassed: the law reads the instantaneous true rate) the gyro row is the
  hub rate ``theta_r_dot + sum b_k eta_dot_k``.

Delays: a short history, not lagged states. The filter proper runs ``L = d T_s / dt``
control steps behind (its mean stepped every control step on the logged torques, its
covariance only at a sample instant, by the multi-step transition ``Phi_g, Q_g`` of the
steps since the last one), fuses each sample at the instant it was taken, and the
correction ``delta`` it makes is carried to now as ``Phi_L delta`` (linear dynamics, the
same known torques): the "now" mean is exactly the lagged posterior propagated with the
commanded torques, for two ``m``-vector products a step (lagged states would multiply the
state's size by ``d T_s / dt``). Channels with different delays are fused in instant
order at the longest delay.

Noise: the sensors' own (white noise, quantisation, the gyro's bias and bias instability,
derived in :mod:`spaceslew.control.sensor_channels`); the truncated modes' ringing as
measurement noise growing with the commanded torque's steps, and a stated model error
``model_error`` as process noise scaled by the torque and by each mode's deflection
(derived in :mod:`spaceslew.control.estimator_model`); floors of ``1e-9`` rad and rad/s,
far below any sensor, so that ideal sensors (no noise) keep the filter well posed. The
estimate is of the modelled hub motion (rigid and ``n`` modes): the truncated modes' own
motion is left out of it and of its covariance.

Every array takes a leading run axis: the model arrays ``(n+1,)`` or ``(nsim, n+1)``, the
channels one run's or ``nsim`` runs' (:func:`channels_of` of a sequence of sensors; runs
that differ in their seed only share one set), ``u0`` a float or ``(nsim,)``; the
measurement floats (one run: floats out) or ``(nsim,)`` arrays. Per step the mean is
propagated (two ``m``-vector products a run); the covariance only when a sample is fused.

Use: ``reset(t0, measurement, at_rest)``, then ``update(t, measurement, torque)`` every
control step (the torque commanded over the step before), ``estimate`` -> (rad, rad/s)
and ``hub_covariance`` its 2 x 2 covariance (``ErrorFeedback.attach_estimator``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from spaceslew.control.base import REST_RATE_TOL, Measurement
from spaceslew.control.estimator_model import congruence, filter_model, start_prior
from spaceslew.control.sensor_channels import Channel, Channels, channels_of, uniform_schedule
from spaceslew.errors import ParameterError, SimulationError

__all__ = [
    "ATTITUDE_FLOOR",
    "DEFAULT_MODEL_ERROR",
    "DEFAULT_N_FLEXIBLE",
    "RATE_FLOOR",
    "REST_PRIOR_RATE_SIGMA",
    "Channel",
    "Channels",
    "HubEstimator",
    "channels_of",
]

#: Flexible modes the estimator carries by default.
DEFAULT_N_FLEXIBLE = 3
#: 1, the relative error of the model's modal gains and frequencies the design estimator
#: states: 0, the design model being the design plant's own (its truncated modes are
#: modelled apart); a law flying a plant it knows less well states its own (module
#: docstring).
DEFAULT_MODEL_ERROR = 0.0
#: rad and rad/s, the measurement-noise floors (module docstring).
ATTITUDE_FLOOR = 1e-9
RATE_FLOOR = 1e-9
#: rad/s, the prior 1-sigma of the rate of a spacecraft taken at rest: uniform within
#: the settling rule's rate tolerance, ``REST_RATE_TOL / sqrt(3)``.
REST_PRIOR_RATE_SIGMA = REST_RATE_TOL / math.sqrt(3.0)


class HubEstimator:
    """The filter of the module docstring.

    Args:
        omega: rad/s, ``(n+1,)`` or ``(nsim, n+1)``, rigid mode first (0).
        gain: 1/(kg^0.5*m), the modal gains ``b_k``, same shape (``gain[..., 0]**2 = 1/I``).
        zeta: 1, the flexible modes' damping ratios in ``[0, 1)``, ``(n,)``, ``(nsim, n)``
            or a number.
        channels: the sensors (:func:`channels_of`).
        max_torque: N*m, ``u0`` (float or ``(nsim,)``): scales the model-error and
            truncated-mode terms.
        truncated: ``(omega, gain)`` of the design model's modes above ``n`` (rad/s,
            1/(kg^0.5*m); ``(r,)`` or ``(nsim, r)``), or None.
        model_error: 1, the relative error ``epsilon`` of the model (module docstring).

    Call :meth:`reset` at the start, then :meth:`update` at every control step (the
    start's own step is a no-op); read :attr:`estimate`.
    """

    def __init__(
        self,
        omega: Any,
        gain: Any,
        zeta: Any,
        channels: Channels,
        max_torque: Any,
        *,
        truncated: tuple[Any, Any] | None = None,
        model_error: float = DEFAULT_MODEL_ERROR,
    ) -> None:
        self.channels = channels
        self.control_dt = channels.control_dt
        self.max_torque = np.asarray(max_torque, dtype=float)
        self.model_error = _checked_model_error(model_error)
        if not np.all(np.isfinite(self.max_torque) & (self.max_torque > 0.0)):
            raise ParameterError(f"max_torque must be > 0 N*m, got {max_torque!r}")
        self._truncated = truncated
        self._delay = np.maximum(channels.attitude.delay_steps, channels.gyro.delay_steps)
        self._gap = int(
            max(channels.attitude.period_steps.max(), channels.gyro.period_steps.max())
        )
        self._span = int(self._delay.max()) + self._gap
        self._x: np.ndarray | None = None
        self._build(omega, gain, zeta)

    def _build(self, omega: Any, gain: Any, zeta: Any) -> None:
        """The model's tables, measurement rows and noise (module docstring)."""
        model = filter_model(
            omega, gain, zeta, self.channels, self.max_torque, self._span, self._truncated,
            self.model_error, (ATTITUDE_FLOOR, RATE_FLOOR),
        )  # fmt: skip
        self.model, self.n_flexible, self._m = model, model.n_flexible, model.m
        self._phi, self._gamma = model.phi, model.gamma
        self._angle_row, self._rate_row, self._gyro_row = (
            model.angle_row, model.rate_row, model.gyro_row,
        )  # fmt: skip
        self._r_attitude, self._r_gyro = model.r_attitude, model.r_gyro
        self._phi1 = model.phi[1]
        self._outputs = np.stack([model.angle_row, model.rate_row], axis=1)  # (B, 2, m)
        self._omega, self._gain = model.omega, model.gain

    def _b(self, rows: Any, array: np.ndarray) -> Any:
        """The model batch index of ``rows`` for ``array`` (leading axis 1: shared)."""
        return rows if array.shape[0] > 1 else np.zeros_like(rows)

    def _table(self, table: np.ndarray, periods: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(r, m, m): ``table[periods[i]]`` of run ``rows[i]``."""
        return table[periods, self._b(rows, table[0])]

    def _propagated(
        self, p: np.ndarray, start: np.ndarray, stop: np.ndarray, rows: np.ndarray
    ) -> np.ndarray:
        """``p`` of ``rows`` at their steps ``start`` carried to ``stop``: ``Phi p Phi^T``
        plus the process noise's parts weighted by the mean squared commanded torque of
        those steps and each mode's squared deflection (estimate and variance)."""
        periods = stop - start
        steps = start[:, None] + np.arange(self._span)[None, :]
        logged = (steps < stop[:, None]) & (steps >= 0) & (steps < self._k)
        torques = np.where(logged, self._torques[rows[:, None], steps % self._ring], 0.0)
        mean_square = np.sum(torques**2, axis=1) / np.maximum(periods, 1)
        modes = slice(2, self._m - 2, 2)
        deflection = self._x[rows][:, modes] ** 2 + np.diagonal(p, axis1=1, axis2=2)[:, modes]
        weights = np.concatenate([np.ones((rows.size, 1)), mean_square[:, None], deflection], 1)
        if self._phi.shape[1] == 1 and np.all(periods == periods[0]):  # one model, one gap
            g, (r, m, _) = int(periods[0]), p.shape
            parts = self.model.q_parts[:, g, 0].reshape(-1, m * m)
            return congruence(p, self._phi[g, 0]) + (weights @ parts).reshape(r, m, m)
        parts = self.model.q_parts[:, periods, self._b(rows, self._phi[0])]
        phi = self._table(self._phi, periods, rows)
        return phi @ p @ np.swapaxes(phi, 1, 2) + np.einsum("rp,prij->rij", weights, parts)

    def _require_reset(self) -> None:
        if self._x is None:
            raise SimulationError("HubEstimator used before reset()")

    def reset(self, t0: float, measurement: Measurement, at_rest: bool) -> None:
        """Start at ``t0`` s from the first samples ``measurement`` (taken ``d T_s`` earlier).

        ``at_rest``: the spacecraft is taken at rest (rate prior 0, 1-sigma
        :data:`REST_PRIOR_RATE_SIGMA`; the first gyro sample then informs the bias), else
        the first gyro sample is its rate (the sensors' rigid coast before the start).
        """
        self._scalar = not any(
            isinstance(v, np.ndarray) for v in (measurement.angle, measurement.rate)
        )
        angle, rate = (
            np.atleast_1d(np.asarray(v, dtype=float))
            for v in (measurement.angle, measurement.rate)
        )
        nsim = max(angle.size, rate.size, self._phi.shape[1], self._delay.size)
        if not (np.all(np.isfinite(angle)) and np.all(np.isfinite(rate)) and math.isfinite(t0)):
            raise ParameterError(
                f"HubEstimator.reset needs a finite start, got t0 = {t0!r} s, {measurement!r}"
            )
        for name, size in (("measurement", angle.size), ("model", self._phi.shape[1])):
            if size not in (1, nsim):
                raise ParameterError(f"the {name} has {size} runs, the batch {nsim}")
        self.nsim, self._t0, self._k = nsim, float(t0), 0
        rows = np.arange(nsim)
        self._delay = np.broadcast_to(self._delay, (nsim,)).copy()
        angle, rate = np.broadcast_to(angle, (nsim,)), np.broadcast_to(rate, (nsim,))
        self._x, self._p = self._prior(rows, angle, rate, at_rest)
        self._last = -self._delay
        self._ring = self._span + 2
        self._torques = np.zeros((nsim, self._ring))
        self._samples = np.full((2, nsim, self._ring), np.nan)
        self._clone_ok = np.ones(nsim, dtype=bool)
        self._uniform = uniform_schedule(self.channels)
        self._zeros = np.zeros(nsim)
        self._previous = np.zeros(nsim)  # N*m, the torque of the step before
        self._ringing_power = np.zeros(nsim)  # (N*m)^2, half the sum of its squared steps
        self._now = np.einsum("rij,rj->ri", self._table(self._phi, self._delay, rows), self._x)

    def _prior(
        self, rows: np.ndarray, angle: np.ndarray, rate: np.ndarray, at_rest: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """The state and covariance at the first samples' instant (hub angle ``angle``)."""
        m, index = self._m, self._b(rows, self._gain)
        r_g = self._r_gyro[self._b(rows, self._r_gyro)]
        r_a, bias = self._r_attitude[self._b(rows, self._r_attitude)], self.channels.bias_sigma
        x, p = start_prior(self._gain[index], self._omega[index], r_a, r_g,
                           np.broadcast_to(bias, rows.shape) ** 2 + RATE_FLOOR**2, angle, rate,
                           REST_PRIOR_RATE_SIGMA if at_rest else None)  # fmt: skip
        self._x, self._p = x, p
        if at_rest:
            row = self._rate_row[self._b(rows, self._rate_row)] + np.eye(m)[m - 2]
            self._update_rows(rows, row, rate, r_g)
        self._clone(rows)
        return self._x, self._p

    def update(self, t: Any, measurement: Measurement, torque: Any) -> None:
        """Take control step ``t`` (s): ``torque`` (N*m) was commanded over the step
        before, ``measurement`` is what the sensors show now. A second call at the same
        step does nothing.

        Raises:
            SimulationError: before :meth:`reset`, or a step that skips control steps.
        """
        self._require_reset()
        now = float(np.max(t)) if isinstance(t, np.ndarray) else float(t)
        k = round((now - self._t0) / self.control_dt)
        if k == self._k:
            return
        if k != self._k + 1:
            raise SimulationError(f"HubEstimator at control step {self._k} was given step {k}")
        u = np.broadcast_to(np.asarray(torque, dtype=float), (self.nsim,))
        if not np.all(np.isfinite(u)):
            raise ParameterError(f"HubEstimator.update needs a finite torque, got {torque!r} N*m")
        self._torques[:, (k - 1) % self._ring] = u
        self._ringing_power += 0.5 * (u - self._previous) ** 2
        self._previous = u
        self._now = self._advance(self._now, u)
        if self._uniform is not None:
            lag = k - self._uniform[4]
            lagged_u = self._torques[:, (lag - 1) % self._ring] if lag >= 1 else self._zeros
        else:
            lag = k - self._delay
            lagged_u = np.where(
                lag >= 1, self._torques[np.arange(self.nsim), (lag - 1) % self._ring], 0.0
            )
        self._x = self._advance(self._x, lagged_u)
        self._k = k
        self._store(k, measurement)
        self._fuse(lag)

    def _advance(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The mean ``x`` (nsim, m) one control period on under the torques ``u``."""
        if self._phi1.shape[0] == 1:
            return x @ self._phi1[0].T + u[:, None] * self._gamma[0]
        return np.einsum("rij,rj->ri", self._phi1, x) + u[:, None] * self._gamma

    def _store(self, k: int, measurement: Measurement) -> None:
        """Keep the samples that arrive at step ``k``, by the step of their instant."""
        ch, values = self.channels, (measurement.angle, measurement.rate)
        for c, channel in enumerate((ch.attitude, ch.gyro)):
            if self._uniform is not None:
                instant = k - self._uniform[2 * c + 1]
                if instant % self._uniform[2 * c] == 0:
                    self._samples[c, :, instant % self._ring] = values[c]
                continue
            instants = k - np.broadcast_to(channel.delay_steps, (self.nsim,))
            periods = np.broadcast_to(channel.period_steps, (self.nsim,))
            fresh = np.flatnonzero(instants % periods == 0)
            value = np.broadcast_to(np.asarray(values[c], dtype=float), (self.nsim,))
            self._samples[c, fresh, instants[fresh] % self._ring] = value[fresh]

    def _fuse(self, lag: Any) -> None:
        """Fuse the samples taken at the runs' lagged steps ``lag``; carry the correction on."""
        if self._uniform is not None:
            n_a, _, n_g, _, _ = self._uniform
            if lag % n_a and lag % n_g:
                return
            lag = np.full(self.nsim, lag)
        slot = lag % self._ring
        values = self._samples[:, np.arange(self.nsim), slot]
        due = np.isfinite(values)
        rows = np.flatnonzero(due[0] | due[1])
        if rows.size == 0:
            return
        sel = self._sel(rows)
        self._p[sel] = self._propagated(self._p[sel], self._last[sel], lag[sel], rows)
        prior = self._x[sel].copy()
        att = rows[due[0, rows]]
        angle_row = self._angle_row[self._b(att, self._angle_row)]
        self._update_rows(att, angle_row, values[0, att], self._noise(att, 0))
        gyro = rows[due[1, rows]]
        fused = gyro[self._clone_ok[gyro]]
        gyro_row = self._gyro_row[self._b(fused, self._gyro_row)]
        self._update_rows(fused, gyro_row, values[1, fused], self._noise(fused, 1))
        self._clone(gyro)
        self._clone_ok[gyro] = True
        self._samples[:, rows, slot[rows]] = np.nan
        self._last[sel] = lag[sel]
        if isinstance(sel, slice) and self._phi.shape[1] == 1 and self._uniform is not None:
            self._now += (self._x - prior) @ self._phi[self._uniform[4], 0].T
        else:
            phi = self._table(self._phi, self._delay[rows], rows)
            self._now[sel] += np.einsum("rij,rj->ri", phi, self._x[sel] - prior)

    def _noise(self, rows: np.ndarray, channel: int) -> np.ndarray:
        """The measurement variance of ``rows``' attitude (0) or gyro (1) sample: the
        sensor's and the truncated modes' ringing (module docstring)."""
        base = (self._r_attitude, self._r_gyro)[channel]
        ringing = self.model.ringing[self._b(rows, self.model.ringing), channel]
        power = self._ringing_power[rows] + (self._previous[rows] ** 2 if channel == 0 else 0.0)
        return base[self._b(rows, base)] + ringing * power

    def _update_rows(self, rows: np.ndarray, h: np.ndarray, y: np.ndarray, r: np.ndarray) -> None:
        """The scalar Kalman update ``y = h x + v`` (variance ``r``) of ``rows``:
        ``P - P h h^T P / (h^T P h + r)``, kept symmetric."""
        if rows.size == 0:
            return
        sel = self._sel(rows)
        p, x = self._p[sel], self._x[sel]
        ph = np.einsum("rij,rj->ri", p, h)
        innovation_var = np.einsum("ri,ri->r", h, ph) + r
        x = x + ph * ((y - np.einsum("ri,ri->r", h, x)) / innovation_var)[:, None]
        g = ph / np.sqrt(innovation_var)[:, None]  # g g^T: symmetric to the last bit
        self._x[sel], self._p[sel] = x, p - g[:, :, None] * g[:, None, :]

    def _sel(self, rows: np.ndarray) -> Any:
        """An index of ``rows`` (sorted, unique): a slice when they are every run."""
        return slice(None) if rows.size == self.nsim else rows

    def _clone(self, rows: np.ndarray) -> None:
        """Set the clone of ``rows`` to their hub angle now (mean and covariance)."""
        if rows.size == 0:
            return
        sel, m = self._sel(rows), self._m
        h, p = self._angle_row[self._b(rows, self._angle_row)], self._p[sel]
        hp = np.einsum("ri,rij->rj", h, p)
        hp[:, m - 1] = np.einsum("rj,rj->r", hp, h)
        p[:, m - 1, :], p[:, :, m - 1] = hp, hp
        self._p[sel] = p
        self._x[sel, m - 1] = np.einsum("ri,ri->r", h, self._x[sel])

    @property
    def started(self) -> bool:
        """Whether :meth:`reset` was called."""
        return self._x is not None

    @property
    def estimate(self) -> tuple[Any, Any]:
        """(rad, rad/s): the hub's angle and rate now (floats for one run)."""
        self._require_reset()
        if self._outputs.shape[0] == 1:
            hub = self._now @ self._outputs[0].T
        else:
            hub = np.einsum("rki,ri->rk", self._outputs, self._now)
        if self._scalar:
            return float(hub[0, 0]), float(hub[0, 1])
        return hub[:, 0], hub[:, 1]

    @property
    def mean(self) -> np.ndarray:
        """The state now (module docstring order, ``m = 3 + 2 n``): ``(m,)`` or ``(nsim, m)``."""
        self._require_reset()
        x = self._now[:, : self._m - 1].copy()
        return x[0] if self._scalar else x

    def _covariance_now(self) -> np.ndarray:
        rows = np.arange(self.nsim)
        return self._propagated(self._p, self._last, np.full(self.nsim, self._k), rows)

    @property
    def covariance(self) -> np.ndarray:
        """The state's covariance now: ``(m, m)`` or ``(nsim, m, m)``."""
        self._require_reset()
        p = self._covariance_now()[:, : self._m - 1, : self._m - 1]
        return p[0] if self._scalar else p

    @property
    def hub_covariance(self) -> np.ndarray:
        """The covariance of the (angle rad, rate rad/s) estimate now: ``(2, 2)`` or
        ``(nsim, 2, 2)``."""
        self._require_reset()
        rows = np.arange(self.nsim)
        h = np.stack(
            [
                self._angle_row[self._b(rows, self._angle_row)],
                self._rate_row[self._b(rows, self._rate_row)],
            ],
            axis=1,
        )
        p = h @ self._covariance_now() @ np.swapaxes(h, 1, 2)
        return p[0] if self._scalar else p

    def reinitialise(
        self,
        omega: Any,
        gain: Any,
        zeta: Any,
        mean: Any,
        covariance: Any,
        model_error: float | None = None,
    ) -> None:
        """Go on with another model (the shared arrays, any ``n``) from the state ``mean``
        ``(m,)``/``(nsim, m)`` and ``covariance`` now (that model's order and units).

        The lagged state is the given one taken back over the delay on the new model and
        the logged torques (its covariance without that span's process noise, so the
        covariance now comes back slightly larger); the gyro's next sample only re-seeds
        its clone (its interval straddles the switch). The truncated modes stay.
        ``model_error``: the new model's stated relative error (None: as before)."""
        self._require_reset()
        if model_error is not None:
            self.model_error = _checked_model_error(model_error)
        self._build(omega, gain, zeta)
        m, rows = self._m, np.arange(self.nsim)
        x = np.broadcast_to(np.asarray(mean, dtype=float), (self.nsim, m - 1))
        p = np.broadcast_to(np.asarray(covariance, dtype=float), (self.nsim, m - 1, m - 1))
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(p))):
            raise ParameterError("HubEstimator.reinitialise needs a finite mean and covariance")
        now, p_now = np.zeros((self.nsim, m)), np.zeros((self.nsim, m, m))
        now[:, :-1], p_now[:, :-1, :-1] = x, p
        lag = self._k - self._delay
        forced = np.zeros((self.nsim, m))
        one = np.ones(self.nsim, dtype=np.int64)
        phi1, gamma = self._table(self._phi, one, rows), self._gamma[self._b(rows, self._gamma)]
        for j in range(self._k - int(self._delay.max()), self._k):
            u = self._torques[:, j % self._ring] if j >= 0 else np.zeros(self.nsim)
            stepped = np.einsum("rij,rj->ri", phi1, forced) + gamma * u[:, None]
            forced = np.where((j >= lag)[:, None], stepped, forced)
        phi = self._table(self._phi, self._delay, rows)
        self._x = np.linalg.solve(phi, (now - forced)[..., None])[..., 0]
        back = np.linalg.inv(phi)
        self._p = back @ p_now @ np.swapaxes(back, 1, 2)
        self._p[:, m - 1, m - 1] = 1.0  # the clone is re-seeded before it is used
        self._last, self._now = lag.copy(), now
        self._clone_ok[:] = False


def _checked_model_error(model_error: float) -> float:
    value = float(model_error)
    if not (math.isfinite(value) and value >= 0.0):
        raise ParameterError(f"model_error must be >= 0 (relative), got {model_error!r}")
    return value
