"""Fixed-final-time LQR with the hard terminal constraint x(t_f) = 0 (the paper's baseline).

The paper compares its law with "a terminally constrained LQR control in which only the
rigid-body mode and the first flexible mode of the spacecraft are measured and modeled",
with torque and torque rate as states and the torque's second derivative as the control,
its final time "selected by trial such that the control just saturates" (Fig 4 text and
the section on control smoothing). This module is that baseline.

The design model, the cost and the solver are in :mod:`spaceslew.control.lqr_solver`;
this module bisects the final time and flies the plan, one run or a batch of ``(nsim,)``
runs (each with its own horizon, on one design).

Feedback form
-------------
Applied in closed loop as the fixed-final-state feedback that RE-PLANS from the current
state at every call: ``w(t) = -B^T W(tau)^{-1} x(t) / r``. In exact arithmetic this is
Bryson's time-varying feedback ``w = -K(t) x - R^{-1} B^T F(t) nu`` with the multiplier
``nu`` eliminated by re-solving it from the current state; on the design model it follows
the same trajectory as the open-loop plan (principle of optimality). Its gains grow
without bound as ``tau -> 0`` (like ``tau^-k``), which a sampled loop cannot follow, so
for the last :data:`DEFAULT_FEEDBACK_CUTOFF` seconds the controller flies the open-loop
continuation of its last plan (``z(t) = expm(H (t - t_a)) z(t_a)``). After ``t_f`` it
regulates with the steady-state (infinite-horizon) LQR of the same ``Q, r``.

Sampled implementation. ``u`` and ``u_dot`` are the controller's own states (starting at
rest). Between calls they follow the current plan's exact flow (``expm(H dt)`` of
``[x, lambda]``, cached per ``dt``), up to ``t_f`` and then the regulator's ``w`` held.
The torque returned is the plan's MEAN ``u`` over the coming hold interval (taken from
the spacing of the last two calls; ``(1/h) int_0^h expm(H s) ds``), so a zero-order hold
delivers each interval's exact impulse. Returning the sample ``u(t_k)`` and holding
``w`` between calls would leave ``x(t_f)`` at 1e-3 to 1e-1 (scaled) at 1 kHz, its O(dt)
errors amplified by the high terminal gains; the mean reaches ~3e-9 on the design model,
falling as ``dt^2`` (``tests/test_lqr.py``). The output is clipped to
``+-u0`` (the actuator limit); on the design model the bisected horizon keeps
``|u| <= u0`` anyway.

Privileged information. Unlike every other law in the package this one needs the modal
coordinates of the two modelled modes (``eta_1, eta_2`` and their rates): it receives a
:class:`ModalMeasurement` and says so with ``needs_modal_state = True``.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from spaceslew.control.base import (
    HoldInterval,
    Measurement,
    ModalMeasurement,
    Target,
    keyword_defaults,
    keyword_settings,
)
from spaceslew.control.lqr_solver import (
    DEFAULT_FEEDBACK_CUTOFF,
    DEFAULT_WEIGHTS,
    N_STATES,
    FloatArray,
    LQRDesign,
    LQRWeights,
    TerminalLQR,
    expm,
    open_loop,
    solver_for,
    stacked_state,
)
from spaceslew.control.rigid import minimum_time
from spaceslew.errors import ParameterError, SimulationError, require_finite, require_positive

if TYPE_CHECKING:
    from spaceslew.params import SpacecraftParams


#: Relative tolerance of the final-time bisection: u0 (1 - tol) <= peak |u| <= u0.
DEFAULT_BISECT_TOL = 1e-3
_MAX_BRACKET_STEPS = 40
_MAX_BISECTIONS = 100


def bisect_final_time(
    design: LQRDesign,
    e0: float,
    e_dot0: float = 0.0,
    weights: LQRWeights = DEFAULT_WEIGHTS,
    tol: float = DEFAULT_BISECT_TOL,
) -> float:
    """s, the horizon whose plan from a rigid error ``(e0, e_dot0)`` just reaches u0.

    Returns the horizon ``T`` with ``u0 (1 - tol) <= max |u| <= u0`` on the design model
    (the paper's "selected by trial such that the control just saturates").
    """
    x0 = design.rigid_state(require_finite("e0", e0), require_finite("e_dot0", e_dot0))
    guess = minimum_time(e0, e_dot0, design.inertia, design.max_torque)
    return horizon_for_peak(design, x0, guess, weights, tol)


def horizon_for_peak(
    design: LQRDesign,
    x0: FloatArray,
    guess: float,
    weights: LQRWeights = DEFAULT_WEIGHTS,
    tol: float = DEFAULT_BISECT_TOL,
    reference_torque: float = 0.0,
) -> float:
    """s, bisection on the horizon from state ``x0`` (``guess`` > 0 s starts the bracket)
    so that the applied torque ``reference_torque + u_error(t)`` (N*m; the error state's
    torque is measured from the torque that holds the target, ``I a_target``) just
    reaches u0."""
    if not 0.0 < tol < 1.0:
        raise ParameterError(f"tol must satisfy 0 < tol < 1, got {tol!r}")
    if not np.any(x0):
        raise ParameterError(f"nothing to slew: initial error state {x0.tolist()} is zero")
    if guess <= 0.0:
        raise ParameterError(
            f"horizon guess must be > 0 s, got {guess!r} (the rigid-body error is zero: "
            "give the LQR a fixed horizon to damp a vibrating structure on target)"
        )
    u0 = design.max_torque

    def peak(horizon: float) -> float:
        torque = open_loop(design, x0, horizon, weights).torque
        return float(np.max(np.abs(torque + reference_torque)))

    low, high = _bracket(peak, guess, u0)
    peak_high = peak(high)
    for _ in range(_MAX_BISECTIONS):
        if peak_high >= u0 * (1.0 - tol):
            return high
        middle = 0.5 * (low + high)
        peak_middle = peak(middle)
        if peak_middle > u0:
            low = middle
        else:
            high, peak_high = middle, peak_middle
    raise SimulationError(
        f"final-time bisection did not converge to tol {tol} in [{low}, {high}] s"
    )


def _bracket(peak: Any, guess: float, u0: float) -> tuple[float, float]:
    """``(low, high)`` s with ``peak(low) > u0 >= peak(high)``, by halving or doubling."""
    low = high = guess
    for _ in range(_MAX_BRACKET_STEPS):
        if peak(low) > u0:
            break
        high, low = low, low / 2.0
    else:
        raise SimulationError(f"no horizon down to {low} s makes the LQR torque reach {u0} N*m")
    if high == low:
        for _ in range(_MAX_BRACKET_STEPS):
            high *= 2.0
            if peak(high) <= u0:
                break
            low = high
        else:
            raise SimulationError(f"no horizon up to {high} s keeps the LQR torque <= {u0} N*m")
    return low, high


class TerminalLQRModal:
    """Terminal-constraint LQR on the rigid and first flexible modes (PRIVILEGED modal state).

    The one law in the package allowed information a real spacecraft would have to
    estimate: it reads the modal coordinates ``eta_1, eta_2`` and their rates from a
    :class:`ModalMeasurement` at every call (``needs_modal_state = True`` tells the
    closed loop to provide it). See the module docstring for the design model, the cost,
    the re-planning feedback, the open-loop tail and the regulator after ``t_f``.

    Args:
        design: the design model.
        weights: Q and r.
        horizon: s, ``t_f - t0``; None: bisected at ``plan`` so the design-model peak
            torque just reaches u0 (:func:`horizon_for_peak`).
        feedback_cutoff: s, the final stretch flown on the open-loop plan.
        bisect_tol: relative tolerance of that bisection.
    """

    name = "lqr-modal"
    needs_modal_state = True

    def __init__(
        self,
        design: LQRDesign,
        weights: LQRWeights = DEFAULT_WEIGHTS,
        horizon: float | None = None,
        feedback_cutoff: float = DEFAULT_FEEDBACK_CUTOFF,
        bisect_tol: float = DEFAULT_BISECT_TOL,
    ) -> None:
        if not isinstance(design, LQRDesign):
            raise ParameterError(f"design must be an LQRDesign, got {type(design).__name__}")
        self.design, self.weights = design, weights
        self.fixed_horizon = None if horizon is None else require_positive("horizon", horizon)
        self.feedback_cutoff = require_positive("feedback_cutoff", feedback_cutoff)
        self.bisect_tol = bisect_tol
        self.horizon = math.nan
        self._solver: TerminalLQR | None = None
        self._target: Target | None = None
        self._scalar = True
        self._final = np.full(1, math.nan)

    @classmethod
    def from_params(cls, params: SpacecraftParams, **settings: Any) -> TerminalLQRModal:
        """Designed on a spacecraft; ``settings``: q_rigid, q_elastic, r, horizon,
        feedback_cutoff, bisect_tol."""
        weight_keys = keyword_settings(LQRWeights)
        weights = LQRWeights(**{k: v for k, v in settings.items() if k in weight_keys})
        rest = {k: v for k, v in settings.items() if k not in weight_keys}
        return cls(LQRDesign.from_params(params), weights, **rest)

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        """Bisect each run's horizon (unless fixed) from its current state and tabulate
        its solver (once per distinct start)."""
        self._t0 = self._t_last = require_finite("t0", float(np.max(t0)))
        self._target, self._solver, self._scalar = target, None, np.ndim(measurement.angle) == 0
        n = int(np.size(measurement.angle))
        self._u, self._u_dot, self._w = np.zeros(n), np.zeros(n), np.zeros(n)
        self._hold, self._holds = 0.0, HoldInterval(self._t0)
        self._z = np.zeros((n, 2 * N_STATES))  # each run's plan [x, lambda] at the last call
        self._planning = np.zeros(n, dtype=bool)  # runs whose plan is live (before t_f)
        self._u_ref = np.atleast_2d(self.design.reference(target, self._t0))[:, 4] * np.ones(n)
        x0 = np.atleast_2d(self._error_state(self._t0, measurement)) * np.ones((n, 1))
        horizons = [self._horizon(run, x0[i], self._u_ref[i]) for i, run in self._starts(n)]
        solvers: dict[float, TerminalLQR] = {}
        for horizon in horizons:
            if horizon not in solvers:
                solvers[horizon] = solver_for(self.design, horizon, self.weights)
        self._solver = solvers[horizons[0]]
        self._solvers = [solvers[h] for h in horizons]
        self._gain = self._solver.steady_gain()
        self._tables = np.array([solvers[h].table for h in horizons])
        self._steps = np.array([solvers[h].step for h in horizons])
        self.horizon = horizons[0] if self._scalar else np.array(horizons)
        self._final = self._t0 + np.array(horizons)

    def _starts(self, n: int) -> list[tuple[int, tuple[float, float, float]]]:
        """Each run's (error, error rate, target torque) at ``t0``, for the horizon guess."""
        angle, rate, acceleration = self._target.state(self._t0)  # type: ignore[union-attr]
        m = self._plan_measurement
        e = np.broadcast_to(np.asarray(m.angle) - angle, (n,))
        e_dot = np.broadcast_to(np.asarray(m.rate) - rate, (n,))
        a = np.broadcast_to(self.design.inertia * np.asarray(acceleration), (n,))
        return [(i, (float(e[i]), float(e_dot[i]), float(a[i]))) for i in range(n)]

    def _horizon(self, start: tuple[float, float, float], x0: FloatArray, u_ref: float) -> float:
        """s, the fixed horizon, or the one bisected from ``x0`` (cached per start)."""
        if self.fixed_horizon is not None:
            return self.fixed_horizon
        e, e_dot, a = start
        guess = minimum_time(e, e_dot, self.design.inertia, self.design.max_torque, target=a)
        return _bisected(
            self.design, self.weights, self.bisect_tol, tuple(x0.tolist()), guess, u_ref
        )

    @property
    def final_time(self) -> Any:
        """s, ``t0 + horizon`` (absolute; of a batch, each run's)."""
        return float(self._final[0]) if self._scalar else self._final

    def _error_state(self, t: float, measurement: Measurement) -> FloatArray:
        """The error state, ``(6,)``, or ``(nsim, 6)`` for a batch."""
        if isinstance(measurement, ModalMeasurement):
            eta, eta_dot = np.asarray(measurement.eta), np.asarray(measurement.eta_dot)
            if eta.shape[-1] < 2 or eta_dot.shape[-1] < 2:
                raise ParameterError(
                    f"{self.name} needs eta and eta_dot of >= 2 modes, got {eta.shape[-1]}, "
                    f"{eta_dot.shape[-1]}"
                )
            u, u_dot = (self._u[0], self._u_dot[0]) if self._scalar else (self._u, self._u_dot)
            x = stacked_state(eta[..., 0], eta[..., 1], eta_dot[..., 0], eta_dot[..., 1], u, u_dot)
        elif self._solver is None:  # planning from a rigid measurement: quiescent modes
            self._plan_measurement = measurement
            x = self.design.rigid_state(measurement.angle, measurement.rate)
        else:
            raise ParameterError(
                f"{self.name} needs a ModalMeasurement (modal coordinates), got "
                f"{type(measurement).__name__}"
            )
        if not np.all(np.isfinite(x)) or not math.isfinite(t):
            raise ParameterError(f"{self.name} got a non-finite time or state: t={t!r}, x={x}")
        if isinstance(measurement, ModalMeasurement) and self._solver is None:
            self._plan_measurement = measurement
        assert self._target is not None
        return x - self.design.reference(self._target, t)

    def __call__(self, t: float, measurement: Measurement) -> Any:
        """N*m: advance the controller's torque states to ``t``, re-plan, output the mean.

        Phases (``tau = t_f - t``): re-planning feedback while ``tau > feedback_cutoff``;
        the last plan, open loop, until ``t_f``; the steady-state regulator after. The
        torque returned is the mean of the planned ``u`` over the coming hold interval
        (the spacing of the last two calls), so a zero-order hold delivers the plan's
        exact impulse; it is clipped to ``+-u0``. Each run of a batch is its own phase.
        """
        solver = self._solver
        if solver is None:
            raise SimulationError(f"controller {self.name!r} called before plan()")
        t = float(np.max(t))
        dt = t - self._t_last
        if not dt >= 0.0:
            raise ParameterError(f"{self.name}: time went back from {self._t_last!r} to {t!r} s")
        if dt > 0.0:
            self._advance(solver, dt)
        self._hold = self._holds.update(t)
        self._t_last = t
        x = np.broadcast_to(self._error_state(t, measurement), self._z[:, :N_STATES].shape)
        tau = self._final - t
        after = tau <= 0.0
        if np.any(after):
            self._planning[after] = False
            self._w[after] = _dot(-self._gain, x[after])
        replan = ~after & ((tau > self.feedback_cutoff) | ~self._planning)
        if np.any(replan):
            rows = np.flatnonzero(replan)
            costate = _solve(self._inverse_riccati(rows, tau[rows]), x[rows])
            self._z[rows] = np.concatenate([x[rows], costate], axis=1)
            self._planning[rows] = True
        u0 = self.design.max_torque
        torque = np.minimum(np.maximum(self._mean_torque(solver), -u0), u0)
        return float(torque[0]) if self._scalar else torque

    def _inverse_riccati(self, rows: NDArray[np.intp], tau: FloatArray) -> FloatArray:
        """``W(tau)`` of each run ``rows`` (:meth:`TerminalLQR.inverse_riccati`, each on
        its own grid)."""
        if rows.size == 1:  # one run: its own solver, the same arithmetic unstacked
            return self._solvers[rows[0]].inverse_riccati(float(tau[0]))[None]
        step = self._steps[rows]
        steps = tau / step
        nearest = np.round(steps)
        k = np.where(np.abs(steps - nearest) < 1e-9, nearest, np.floor(steps)).astype(np.intp)
        k = np.clip(k, 0, self._tables.shape[1] - 1)
        rest = tau - k * step
        W = self._tables[rows, k]
        off = np.abs(rest) > 1e-9 * step
        if np.any(off):
            H = self._solver.H  # type: ignore[union-attr]
            phi = expm(-H * rest[off][:, None, None])
            W[off] = self._solver._mobius(phi, W[off])  # type: ignore[union-attr]
        return W

    def _advance(self, solver: TerminalLQR, dt: float) -> None:
        """The torque states after ``dt``: each live plan's exact flow up to its ``t_f``,
        then the regulator's ``w`` held."""
        rest = np.full(self._u.size, dt)
        live = np.flatnonzero(self._planning)
        if live.size:
            span = np.minimum(dt, self._final[live] - self._t_last)
            self._z[live] = _flow(solver.transition, span, self._z[live])
            self._u[live], self._u_dot[live] = (
                self._z[live, 4] + self._u_ref[live],
                self._z[live, 5],
            )
            rest[live] = dt - span
            ended = live[rest[live] > 0.0]
            self._w[ended] = _dot(-self._gain, self._z[ended, :N_STATES])
            self._planning[ended] = False
            rest[live[rest[live] <= 0.0]] = 0.0
        held = np.flatnonzero(~self._planning & (rest > 0.0))
        self._u[held], self._u_dot[held] = _held(
            self._u[held], self._u_dot[held], self._w[held], rest[held]
        )

    def _mean_torque(self, solver: TerminalLQR) -> FloatArray:
        """N*m, each run's mean of ``u`` over ``[t, t + hold]`` (plan to ``t_f``, then ``w``
        held)."""
        h = self._hold
        if h == 0.0:
            return self._u.copy()
        mean = _held_mean(self._u, self._u_dot, self._w, h)
        live = np.flatnonzero(self._planning)
        if not live.size:
            return mean
        z = self._z[live]
        span = np.minimum(h, self._final[live] - self._t_last)
        plan_mean = _flow(solver.mean_map, span, z)[:, 4] + self._u_ref[live]
        mean[live] = plan_mean
        short = span < h
        if np.any(short):
            z_f = _flow(solver.transition, span[short], z[short])
            w_f = _dot(-self._gain, z_f[:, :N_STATES])
            u_ref = self._u_ref[live[short]]
            rest = _held_mean(z_f[:, 4] + u_ref, z_f[:, 5], w_f, h - span[short])
            mean[live[short]] = (span[short] * plan_mean[short] + (h - span[short]) * rest) / h
        return mean

    @property
    def internal_torque(self) -> tuple[Any, Any]:
        """(u N*m, u_dot N*m/s): the controller's own torque states (unclipped; of a batch,
        each run's)."""
        if self._scalar:
            return float(self._u[0]), float(self._u_dot[0])
        return self._u, self._u_dot

    def settings(self) -> dict[str, float | str | bool]:
        return {
            "law": self.name,
            "inertia": self.design.inertia,
            "max_torque": self.design.max_torque,
            "design_omega": self.design.omega,
            "horizon": self.horizon if self._scalar else float(self.horizon[0]),  # run 0's
            "q_rigid": self.weights.q_rigid,
            "q_elastic": self.weights.q_elastic,
            "r": self.weights.r,
            "feedback_cutoff": self.feedback_cutoff,
            "bisect_tol": self.bisect_tol,
            "privileged_modal_state": True,
        }


@functools.lru_cache(maxsize=4096)
def _bisected(
    design: LQRDesign,
    weights: LQRWeights,
    tol: float,
    x0: tuple[float, ...],
    guess: float,
    reference_torque: float,
) -> float:
    """s, :func:`horizon_for_peak` (a pure function of its arguments, so remembered: a
    batch's runs with one start, and a run planned again, bisect once)."""
    return horizon_for_peak(design, np.array(x0), guess, weights, tol, reference_torque)


def _held(u: Any, u_dot: Any, w: Any, dt: Any) -> tuple[Any, Any]:
    """(u, u_dot) after ``dt`` s with ``u_ddot = w`` held."""
    return u + (u_dot + 0.5 * w * dt) * dt, u_dot + w * dt


def _held_mean(u: Any, u_dot: Any, w: Any, dt: Any) -> Any:
    """Mean of u over ``dt`` s with ``u_ddot = w`` held."""
    return u + (0.5 * u_dot + w * dt / 6.0) * dt


def _dot(gain: FloatArray, x: FloatArray) -> FloatArray:
    """``(m,)``: ``gain @ x[i]`` for each row, by the same BLAS call as one row alone."""
    if x.shape[0] == 1:
        return np.array([gain @ x[0]])
    return np.matmul(gain[None, None, :], x[:, :, None])[:, 0, 0]


def _solve(W: FloatArray, x: FloatArray) -> FloatArray:
    """``(m, n)``: ``solve(W[i], x[i])`` for each row."""
    if x.shape[0] == 1:
        return np.linalg.solve(W[0], x[0])[None]
    return np.linalg.solve(W, x[:, :, None])[:, :, 0]


def _flow(matrix_of: Any, spans: FloatArray, z: FloatArray) -> FloatArray:
    """``matrix_of(span_i) @ z[i]`` for each row, one matrix per distinct span."""
    if z.shape[0] == 1:
        return (matrix_of(float(spans[0])) @ z[0])[None]  # type: ignore[no-any-return]
    out = np.empty_like(z)
    for span in np.unique(spans):
        rows = spans == span
        out[rows] = np.matmul(matrix_of(float(span))[None], z[rows][:, :, None])[:, :, 0]
    return out


#: The settings :meth:`TerminalLQRModal.from_params` accepts and their defaults: the
#: weights' and the constructor's other keywords.
LQR_DEFAULTS = keyword_defaults(LQRWeights) | keyword_defaults(
    TerminalLQRModal, "design", "weights"
)
LQR_SETTINGS = frozenset(LQR_DEFAULTS)
