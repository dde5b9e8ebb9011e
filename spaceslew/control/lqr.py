"""Fixed-final-time LQR with the hard terminal constraint x(t_f) = 0 (the paper's baseline).

The paper compares its law with "a terminally constrained LQR control in which only the
rigid-body mode and the first flexible mode of the spacecraft are measured and modeled",
with torque and torque rate as states and the torque's second derivative as the control,
its final time "selected by trial such that the control just saturates" (Fig 4 text and
the section on control smoothing). This module is that baseline.

The design model, the cost and the solver are in :mod:`spaceslew.control.lqr_solver`.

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

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from spaceslew.control.base import (
    HoldInterval,
    Measurement,
    ModalMeasurement,
    Target,
    keyword_defaults,
    keyword_settings,
)
from spaceslew.control.lqr_solver import (
    DEFAULT_BISECT_TOL,
    DEFAULT_FEEDBACK_CUTOFF,
    DEFAULT_WEIGHTS,
    N_STATES,
    FloatArray,
    LQRDesign,
    LQRWeights,
    TerminalLQR,
    horizon_for_peak,
    solver_for,
)
from spaceslew.control.rigid import minimum_time
from spaceslew.errors import ParameterError, SimulationError, require_finite, require_positive

if TYPE_CHECKING:
    from spaceslew.params import SpacecraftParams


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

    @classmethod
    def from_params(cls, params: SpacecraftParams, **settings: Any) -> TerminalLQRModal:
        """Designed on a spacecraft; ``settings``: q_rigid, q_elastic, r, horizon,
        feedback_cutoff, bisect_tol."""
        weight_keys = keyword_settings(LQRWeights)
        weights = LQRWeights(**{k: v for k, v in settings.items() if k in weight_keys})
        rest = {k: v for k, v in settings.items() if k not in weight_keys}
        return cls(LQRDesign.from_params(params), weights, **rest)

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        """Bisect the horizon (unless fixed) from the current state and build the solver."""
        self._t0 = self._t_last = require_finite("t0", t0)
        self._target, self._solver = target, None
        self._u = self._u_dot = self._w = self._hold = 0.0
        self._holds = HoldInterval(self._t0)
        self._z: FloatArray | None = None  # the plan's [x, lambda] at the last call
        self._u_ref = float(self.design.reference(target, self._t0)[4])
        x0 = self._error_state(self._t0, measurement)
        if self.fixed_horizon is not None:
            self.horizon = self.fixed_horizon
        else:
            angle, rate, _ = target.state(self._t0)
            guess = minimum_time(
                measurement.angle - angle,
                measurement.rate - rate,
                self.design.inertia,
                self.design.max_torque,
                target=self.design.inertia * target.acceleration,
            )
            self.horizon = horizon_for_peak(
                self.design, x0, guess, self.weights, self.bisect_tol, self._u_ref
            )
        self._solver = solver_for(self.design, self.horizon, self.weights)
        self._gain = self._solver.steady_gain()

    @property
    def final_time(self) -> float:
        """s, ``t0 + horizon`` (absolute)."""
        return self._t0 + self.horizon

    def _error_state(self, t: float, measurement: Measurement) -> FloatArray:
        if isinstance(measurement, ModalMeasurement):
            eta, eta_dot = measurement.eta, measurement.eta_dot
            if len(eta) < 2 or len(eta_dot) < 2:
                raise ParameterError(
                    f"{self.name} needs eta and eta_dot of >= 2 modes, got {len(eta)}, "
                    f"{len(eta_dot)}"
                )
            x = np.array([eta[0], eta[1], eta_dot[0], eta_dot[1], self._u, self._u_dot])
        elif self._solver is None:  # planning from a rigid measurement: quiescent modes
            x = self.design.rigid_state(measurement.angle, measurement.rate)
        else:
            raise ParameterError(
                f"{self.name} needs a ModalMeasurement (modal coordinates), got "
                f"{type(measurement).__name__}"
            )
        if not np.all(np.isfinite(x)) or not math.isfinite(t):
            raise ParameterError(f"{self.name} got a non-finite time or state: t={t!r}, x={x}")
        assert self._target is not None
        return x - self.design.reference(self._target, t)

    def __call__(self, t: float, measurement: Measurement) -> float:
        """N*m: advance the controller's torque states to ``t``, re-plan, output the mean.

        Phases (``tau = t_f - t``): re-planning feedback while ``tau > feedback_cutoff``;
        the last plan, open loop, until ``t_f``; the steady-state regulator after. The
        torque returned is the mean of the planned ``u`` over the coming hold interval
        (the spacing of the last two calls), so a zero-order hold delivers the plan's
        exact impulse; it is clipped to ``+-u0``.
        """
        solver = self._solver
        if solver is None:
            raise SimulationError(f"controller {self.name!r} called before plan()")
        dt = t - self._t_last
        if not dt >= 0.0:
            raise ParameterError(f"{self.name}: time went back from {self._t_last!r} to {t!r} s")
        if dt > 0.0:
            self._advance(solver, dt)
        self._hold = self._holds.update(t)
        self._t_last = t
        x = self._error_state(t, measurement)
        tau = self.final_time - t
        if tau <= 0.0:
            self._z, self._w = None, float(-self._gain @ x)
        elif tau > self.feedback_cutoff or self._z is None:
            self._z = np.concatenate([x, solver.costate(tau, x)])
        u0 = self.design.max_torque
        return min(max(self._mean_torque(solver), -u0), u0)

    def _advance(self, solver: TerminalLQR, dt: float) -> None:
        """The torque states after ``dt``: the plan's exact flow up to ``t_f``, then the
        regulator's ``w`` held."""
        if self._z is not None:
            span = min(dt, self.final_time - self._t_last)
            self._z = solver.transition(span) @ self._z
            self._u, self._u_dot = float(self._z[4]) + self._u_ref, float(self._z[5])
            dt -= span
            if dt <= 0.0:
                return
            self._w = float(-self._gain @ self._z[:N_STATES])
            self._z = None
        self._u, self._u_dot = _held(self._u, self._u_dot, self._w, dt)

    def _mean_torque(self, solver: TerminalLQR) -> float:
        """N*m, mean of ``u`` over ``[t, t + hold]`` (plan to ``t_f``, then ``w`` held)."""
        h = self._hold
        if h == 0.0:
            return self._u
        if self._z is None:
            return _held_mean(self._u, self._u_dot, self._w, h)
        span = min(h, self.final_time - self._t_last)
        plan_mean = float((solver.mean_map(span) @ self._z)[4]) + self._u_ref
        if span >= h:
            return plan_mean
        z_f = solver.transition(span) @ self._z
        w_f = float(-self._gain @ z_f[:N_STATES])
        rest = _held_mean(float(z_f[4]) + self._u_ref, float(z_f[5]), w_f, h - span)
        return (span * plan_mean + (h - span) * rest) / h

    @property
    def internal_torque(self) -> tuple[float, float]:
        """(u N*m, u_dot N*m/s): the controller's own torque states (unclipped)."""
        return self._u, self._u_dot

    def settings(self) -> dict[str, float | str | bool]:
        return {
            "law": self.name,
            "inertia": self.design.inertia,
            "max_torque": self.design.max_torque,
            "design_omega": self.design.omega,
            "horizon": self.horizon,
            "q_rigid": self.weights.q_rigid,
            "q_elastic": self.weights.q_elastic,
            "r": self.weights.r,
            "feedback_cutoff": self.feedback_cutoff,
            "bisect_tol": self.bisect_tol,
            "privileged_modal_state": True,
        }


def _held(u: float, u_dot: float, w: float, dt: float) -> tuple[float, float]:
    """(u, u_dot) after ``dt`` s with ``u_ddot = w`` held."""
    return u + (u_dot + 0.5 * w * dt) * dt, u_dot + w * dt


def _held_mean(u: float, u_dot: float, w: float, dt: float) -> float:
    """Mean of u over ``dt`` s with ``u_ddot = w`` held."""
    return u + (0.5 * u_dot + w * dt / 6.0) * dt


#: The settings :meth:`TerminalLQRModal.from_params` accepts and their defaults: the
#: weights' and the constructor's other keywords.
LQR_DEFAULTS = keyword_defaults(LQRWeights) | keyword_defaults(
    TerminalLQRModal, "design", "weights"
)
LQR_SETTINGS = frozenset(LQR_DEFAULTS)
