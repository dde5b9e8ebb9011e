"""Rigid-body minimum-time slew: eqs (6)-(10) and the closed-loop bang-bang law (7)-(8).

The rigid body ``I e_ddot = u - a``, ``|u| <= u0`` (eqs 6 and 26; ``a = I
theta_ddot_target`` is zero for a fixed or constant-rate target) reaches the origin of
the error plane fastest with at most one switch between the saturated torques, the
switch happening on the parabolic curve ``s = 0`` of eq (8) (eq 36 with asymmetric
bounds, see :mod:`spaceslew.control.tracking`).
"""

from __future__ import annotations

import math

from spaceslew.control.arrays import SCALAR, Ops, checked_positive, ops_of
from spaceslew.control.base import ErrorFeedback
from spaceslew.control.tracking import (
    arc_torques,
    equivalent_rest_angle,
    parabolic_sign,
    parabolic_switching_function,
    switch_point,
)
from spaceslew.errors import require_finite, require_positive


def switching_function(
    e: float, e_dot: float, inertia: float, max_torque: float, target: float = 0.0
) -> float:
    """rad, the parabolic switching function s of eq (8) (first branch).

    .. math:: s = e + \\frac{I \\dot e |\\dot e|}{2 u_0}

    With a target torque ``a = I theta_ddot_target`` (N*m) it is eq (36):
    ``u0`` becomes ``u0 + a sgn(e_dot)``.
    """
    return parabolic_switching_function(e, e_dot, target, inertia, max_torque)


def arc_times(
    e0: float,
    e_dot0: float,
    inertia: float,
    max_torque: float,
    target: float = 0.0,
    xp: Ops | None = None,
) -> tuple[float, float, float]:
    """``(sgn(s0), t1, t_f)``: the first arc's sign, the switch time and the final time (s).

    The first arc (torque on the error ``u1``, eq 39) runs from ``(e0, e_dot0)`` to the
    switch point (42)-(43) of its equivalent rest angle (28); the second (``u2``) from
    there to the origin:

    .. math:: t_1 = I\\frac{\\dot e_{switch} - \\dot e_0}{u_1}, \\qquad
              t_f = t_1 - I\\frac{\\dot e_{switch}}{u_2}
    """
    xp = xp or ops_of(e0, e_dot0, inertia, max_torque, target)
    sign = parabolic_sign(e0, e_dot0, target, inertia, max_torque, xp)
    u1, u2 = arc_torques(sign, target, max_torque, xp)
    e_hat0 = equivalent_rest_angle(e0, e_dot0, u1, inertia)
    _, rate_switch = switch_point(e_hat0, sign, target, inertia, max_torque, xp)
    t1 = xp.maximum(inertia * (rate_switch - e_dot0) / u1, 0.0)
    return sign, t1, t1 - inertia * rate_switch / u2


def minimum_time(
    e0: float, e_dot0: float, inertia: float, max_torque: float, target: float = 0.0
) -> float:
    """s, eq (9): the minimum time from ``(e0, e_dot0)`` (rad, rad/s) to the origin.

    .. math::
        t_f = \\frac{I \\dot e_0}{u_0} \\mathrm{sgn}(s_0)
            + 2 \\sqrt{\\frac{I}{u_0} e_0 \\mathrm{sgn}(s_0)
                       + \\frac{1}{2} \\left(\\frac{I \\dot e_0}{u_0}\\right)^2}

    The OCR of (9) prints ``theta_0`` where ``theta_dot_0`` belongs (first term and the
    square); the form above follows from integrating the two arcs (:func:`arc_times`) and
    reduces to (10) for ``e_dot0 = 0``. ``target`` (N*m, ``I theta_ddot_target``) gives
    the time of the asymmetric problem (eqs 38-43).
    """
    for name, value in (("e0", e0), ("e_dot0", e_dot0), ("target", target)):
        require_finite(name, value)
    require_positive("inertia", inertia)
    require_positive("max_torque", max_torque)
    return arc_times(e0, e_dot0, inertia, max_torque, target)[2]


def rest_to_rest_time(angle: float, inertia: float, max_torque: float) -> float:
    """s, eq (10): ``t_f = 2 sqrt(I |angle| / u0)``, the bound for every rest-to-rest slew."""
    require_finite("angle", angle)
    require_positive("inertia", inertia)
    require_positive("max_torque", max_torque)
    return 2.0 * math.sqrt(inertia * abs(angle) / max_torque)


class BangBang(ErrorFeedback):
    """Closed-loop time-optimal bang-bang, eqs (7)-(8), for fixed, moving and
    accelerating targets.

    .. math::
        u = -u_0\\,\\mathrm{sgn}(s) \\ (s \\ne 0), \\qquad
        u = -u_0\\,\\mathrm{sgn}(\\dot e) \\ (s = 0,\\ \\dot e \\ne 0), \\qquad
        u = a \\ (e = \\dot e = 0)

    with ``s`` of eq (8), or of eq (36) for a target of constant acceleration (bounds
    ``-u0 - a <= I e_ddot <= u0 - a``; ``a`` is the torque that holds the target once
    reached). The second case is the second branch of (8): on the curve the arc itself
    leads to the origin.

    Sampled-data behaviour (``control_dt=None``, the law as printed). Evaluated every
    ``dt`` and held, the law switches up to one step late; the state then runs parallel
    to the curve, overshoots the origin by up to ``2 |e_dot_switch| dt`` (0.02 deg for the
    15 deg slew of the default spacecraft at 1 kHz), returns along the curve within about
    0.1 s, and from then on chatters between ``+u0`` and ``-u0`` every step or two within
    one step of the curve, the error staying below ``u0 dt^2 / I``. The exact cases ``s = 0``
    and the origin are kept but are almost never hit by a sampled state.

    ``control_dt=dt`` (s) gives the law's sampled-data form: the torque held over
    ``[t, t + dt)`` is the mean over that interval of the continuous law's torque along
    its own trajectory from the measured state (closed form from :func:`arc_times`).
    The sampled rate then follows the continuous optimum exactly and the angle to
    ``O(u0 dt^2 / I)``; the step containing the switch carries one intermediate torque,
    the step containing ``t_f`` stops the error rate, and the state then rests with
    ``|e| <= u0 dt^2 / (8 I)`` and the holding torque ``a``: one sign change, no chatter.

    Args:
        inertia: kg*m^2, design total rigid inertia I.
        max_torque: N*m, design torque limit u0.
        control_dt: s, the hold period of the sampled-data form, or None for the law
            evaluated pointwise.
    """

    name = "bang-bang"

    def __init__(self, inertia: float, max_torque: float, control_dt: float | None = None) -> None:
        super().__init__(inertia, max_torque)
        self.control_dt = None
        if control_dt is not None:
            self.control_dt = checked_positive("control_dt", control_dt)
        self.planned_time = math.nan
        self._xp = SCALAR

    def settings(self) -> dict[str, float | str | bool]:
        extra: dict[str, float | str | bool] = {"sampled": self.control_dt is not None}
        if self.control_dt is not None:
            extra["control_dt"] = self.control_dt
        return super().settings() | extra

    def _plan(self, e0: float, e_dot0: float) -> None:
        """Store ``planned_time`` (s), the minimum time (9) from the start."""
        a, inertia, u0 = self.target_torque, self.inertia, self.max_torque
        self._xp = ops_of(e0, e_dot0, a, inertia, u0, self.control_dt)
        self.planned_time = arc_times(e0, e_dot0, inertia, u0, a, self._xp)[2]

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        if self.control_dt is None:
            return self._pointwise(e, e_dot)
        return self._step_mean(e, e_dot, self.control_dt)

    def _pointwise(self, e: float, e_dot: float) -> float:
        xp = self._xp
        s = parabolic_switching_function(
            e, e_dot, self.target_torque, self.inertia, self.max_torque, xp
        )
        on_curve = xp.where(e_dot != 0.0, -self.max_torque * xp.sgn(e_dot), self.target_torque)
        return xp.where(s != 0.0, -self.max_torque * xp.sgn(s), on_curve)

    def _step_mean(self, e: float, e_dot: float, dt: float) -> float:
        xp = self._xp
        sign, t1, t_f = arc_times(e, e_dot, self.inertia, self.max_torque, self.target_torque, xp)
        first, both = xp.minimum(t1, dt), xp.minimum(t_f, dt)
        saturated = self.max_torque * sign * (both - 2.0 * first)
        return (saturated + self.target_torque * (dt - both)) / dt
