"""Exact rigid-body references: the time-optimal bang-bang manoeuvre in closed form.

:class:`RigidIntercept` is the rigid body ``I e_ddot = u - a`` under the bang-bang law,
sampled analytically (no simulation): the dashed references of Figs 3 and 6, the
intercept of Fig 5, and the rigid reference of the two-body figures. :class:`Trace` is a
sampled curve with the fields the plots read.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.control.rigid import arc_times
from spaceslew.control.tracking import (
    arc_torques,
    equivalent_rest_angle,
    parabolic_switching_function,
    switch_point,
    target_torque,
)

__all__ = ["RigidIntercept", "Trace"]


@dataclass(frozen=True)
class RigidIntercept:
    """The exact time-optimal rigid-body manoeuvre from ``(e0, e_dot0)`` to the origin.

    The rigid body ``I e_ddot = u - a`` (eq 26, ``a = I theta_ddot_target``) under the
    bang-bang law ``u = -u0 sgn(s)`` (eqs 7-8, 36) runs two saturated arcs, the first
    with torque ``u1`` on the error until the switch time ``t1``, the second with ``u2``
    until ``t_f`` (eqs 38-43; times from :func:`spaceslew.control.rigid.arc_times`), and
    then holds the origin with ``u = a``. With ``a = 0`` and ``e_dot0 = 0`` this is the
    rest-to-rest slew of eq (10): ``t1 = t_f / 2``.

    Attributes:
        e0: rad; e_dot0: rad/s; inertia: kg*m^2 (total, appendages rigid);
        max_torque: N*m, u0; target_acceleration: rad/s^2; label: legend text.
    """

    e0: float
    e_dot0: float
    inertia: float
    max_torque: float
    target_acceleration: float = 0.0
    label: str = "rigid bang-bang (exact)"

    @property
    def target_torque(self) -> float:
        """N*m, a = I theta_ddot_target (refused if |a| >= u0)."""
        return target_torque(self.inertia, self.target_acceleration, self.max_torque)

    @property
    def times(self) -> tuple[float, float]:
        """(t1, t_f), s: switch time and final time."""
        _, t1, t_f = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return t1, t_f

    @property
    def arc_torques(self) -> tuple[float, float]:
        """N*m, (u1, u2) of eq (39): the torque on the error on each arc."""
        sign, _, _ = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return arc_torques(sign, self.target_torque, self.max_torque)

    @property
    def rest_angle(self) -> float:
        """rad, e_hat0 of eq (28): where the first arc crosses e_dot = 0."""
        return equivalent_rest_angle(self.e0, self.e_dot0, self.arc_torques[0], self.inertia)

    @property
    def switch(self) -> tuple[float, float]:
        """(e_switch rad, e_dot_switch rad/s) of eqs (42)-(43)."""
        sign, _, _ = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return switch_point(
            self.rest_angle, sign, self.target_torque, self.inertia, self.max_torque
        )

    def sample(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """The state at times ``t`` (s): ``error`` (rad), ``error_rate`` (rad/s),
        ``torque`` (N*m, on the body: ``u = I e_ddot + a``)."""
        t = np.asarray(t, dtype=float)
        (t1, t_f), (u1, u2) = self.times, self.arc_torques
        e_sw, rate_sw = self._state_after(t1, u1, self.e0, self.e_dot0)
        tau1, tau2 = np.minimum(t, t1), np.clip(t - t1, 0.0, t_f - t1)
        first = self._state_after(tau1, u1, self.e0, self.e_dot0)
        second = self._state_after(tau2, u2, e_sw, rate_sw)
        on_first = t < t1
        error = np.where(on_first, first[0], second[0])
        rate = np.where(on_first, first[1], second[1])
        net = np.where(on_first, u1, np.where(t < t_f, u2, 0.0))
        return {"error": error, "error_rate": rate, "torque": net + self.target_torque}

    def _state_after(
        self, tau: Any, u: float, e: float, e_dot: float
    ) -> tuple[np.ndarray, np.ndarray]:
        accel = u / self.inertia
        return e + e_dot * tau + 0.5 * accel * tau**2, e_dot + accel * tau

    def trace(self, t_end: float, n: int = 2001) -> Trace:
        """A plottable trace (t, error, error_rate, torque) on [0, t_end] s."""
        t_f = self.times[1]
        t = np.union1d(np.linspace(0.0, t_end, n), [self.times[0], t_f])
        t = t[t <= t_end]
        return Trace(t=t, label=self.label, **self.sample(t))

    def switching_function(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """rad, s_p of eq (36) (vectorised), zero on the two arcs into the origin."""
        return np.vectorize(parabolic_switching_function, otypes=[float])(
            e, e_dot, self.target_torque, self.inertia, self.max_torque
        )


@dataclass(frozen=True)
class Trace:
    """A sampled curve with the fields the plots read (SI units)."""

    t: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    torque: np.ndarray
    label: str = "reference"
