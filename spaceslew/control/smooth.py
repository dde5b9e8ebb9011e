"""The paper's smooth near-minimum-time law: eqs (11)-(22), with (33) and (44)-(47).

.. math::
    u = \\left[a - (u_0 + a\\,\\mathrm{sgn}(s)) \\tanh\\frac{s}{1-\\alpha}\\right] m(t)
    \\qquad (44), \\qquad
    s = e + \\frac{|e_{switch}|}{2}\\left[\\tanh\\frac{\\dot e + \\varphi}{1-\\beta}
        + \\tanh\\frac{\\dot e - \\varphi}{1-\\beta}\\right] \\qquad (21)

``a = I theta_ddot_target`` (N*m); with ``a = 0`` (fixed or constant-rate target) (44) is
the rest-to-rest law (20). ``m(t)`` is the rise multiplier (12), ``tanh(s/(1-alpha))``
the smoothed sgn (11), and (21) a switching line through the origin whose vertical parts
``e = -|e_switch| sgn(e_dot)`` (for ``|e_dot| >> 1 - beta``) force the switch at
``e_switch``; near ``e_dot = 0`` its slope is set by beta and the deadband phi.

The unit of the tanh arguments. The paper does not say in which unit e, e_dot, s and
phi enter the tanh functions, and its figures depend on it: the smoothing widths
``1 - alpha`` and ``1 - beta`` are pure numbers. ``tanh_unit="rad"`` (default) uses the
SI values; ``"deg"`` multiplies e, e_dot and e_switch by ``k = 180/pi`` first (phi is
then in deg/s). With rad, the 15 deg slew of the default spacecraft starts at
``|s|/(1-alpha) = 0.26/0.07 = 3.7`` (alpha = 0.93) and, since s moves at about
``e_dot = 0.2 rad/s`` near the switch, the torque takes about ``2 (1-alpha)/0.2 = 0.7 s``
(a quarter of the slew) to cross from ``+0.76 u0`` to ``-0.76 u0``: a soft switch and a
torque well below u0 on much of the first arc. With deg the same crossing takes about
12 ms and the profile is the near-bang-bang of the paper's Fig 3. Both readings are
kept; the unit is recorded in :meth:`SmoothSlew.settings`.

Measured on the exact rigid body, 15 deg rest-to-rest, 1 kHz (``scripts/
control_law_study.py``; manoeuvre time: |e| <= 0.05 deg and |e_dot| <= 0.05 deg/s from
then on; t_min = 2.534 s by (10)): Fig 3 settings 6.68 s in rad (the soft switch
overshoots by 0.1 deg, then the state slides back along the line with the time constant
``|e_switch| / (1 - beta)`` = 4.4 s), 2.70 s in deg; Fig 4 settings 7.88 s in rad,
3.01 s in deg. Near the origin the deg reading's rate gain is ``k^2 = 3283`` times the
rad one's: sampled at 1 kHz its sliding is unstable (:meth:`SmoothSlew.max_stable_step`
is 60 us for Fig 3, 190 us for Fig 4) and after the arrival the torque chatters between
about ``+u0`` and ``-u0`` at every step; at 24 us the Fig 3 run slides smoothly, with
the same 2.70 s and a single sign change.

Where e_switch comes from (plan time, from the initial error): ``sgn(s_p0)`` (36); the
equivalent rest angle after the rise, (33) (the rise-corrected (37) for ``a != 0``, as
derived in :mod:`spaceslew.control.tracking`); the switch point (29) / (43); and, with
feedforward and ``a != 0``, the offset (46) by which the torque's zero crossing sits
away from ``s = 0``, removed as in (47). The switching line takes ``|e_switch|``: no
offset of e is needed, because for the motion towards the origin (``sgn(e_dot) =
-sgn(e_switch)``) the vertical part ``e = -|e_switch| sgn(e_dot)`` is ``e_switch`` itself.
"""

from __future__ import annotations

import math

import numpy as np

from spaceslew.control.arrays import (
    ARRAY,
    SCALAR,
    Ops,
    checked_positive,
    checked_unit_interval,
    ops_of,
)
from spaceslew.control.base import ErrorFeedback
from spaceslew.control.tracking import (
    corrected_switch_point,
    parabolic_sign,
    rise_corrected_rest_angle,
    switch_point,
    tanh_switch_offset,
)
from spaceslew.errors import (
    ParameterError,
    SimulationError,
)

#: rad -> tanh-argument unit, for each accepted ``tanh_unit``.
TANH_UNITS: dict[str, float] = {"rad": 1.0, "deg": 180.0 / math.pi}

#: Settings of the paper's Fig 3 (15 deg rest-to-rest, near bang-bang); phi is not given.
FIG3_SETTINGS: dict[str, float] = {"T1": 0.35, "alpha": 0.93, "beta": 0.97, "phi": 0.0}
#: Settings of the paper's Fig 4 (relaxed smoothing, compared with the LQR); phi not given.
FIG4_SETTINGS: dict[str, float] = {"T1": 1.0, "alpha": 0.92, "beta": 0.92, "phi": 0.0}


def tanh_sign(s: float, alpha: float) -> float:
    """Eq (11): ``sgn(s) ~ tanh(s / (1 - alpha))``, ``0 <= alpha < 1`` (sharper as alpha -> 1)."""
    alpha = checked_unit_interval("alpha", alpha)
    return ops_of(s, alpha).tanh(s / (1.0 - alpha))


def _rise_fraction(t: float, T1: float, xp: Ops = SCALAR, divisor: float | None = None) -> float:
    """tau of eq (12), clipped to [0, 1]: 0 before the start; T1 = 0 means no rise.
    ``divisor``: T1, or 1 where T1 = 0 (precomputed by the law)."""
    divisor = xp.where(T1 > 0.0, T1, 1.0) if divisor is None else divisor
    ramp = xp.minimum(xp.maximum(t / divisor, 0.0), 1.0)
    return xp.where(t >= T1, 1.0, ramp)


def _multiplier(t: float, T1: float, xp: Ops = SCALAR, divisor: float | None = None) -> float:
    """m(t) of eq (12), T1 not validated."""
    tau = _rise_fraction(t, T1, xp, divisor)
    return tau * tau * (3.0 - 2.0 * tau)


def rise_multiplier(t: float, T1: float) -> float:
    """Eq (12): ``m(t) = tau^2 (3 - 2 tau)``, ``tau = min(t/T1, 1)``; 0 before t = 0.

    ``m(0) = m_dot(0) = 0`` and ``m(T1) = 1``, ``m_dot(T1) = 0``: the torque starts and
    finishes its rise with zero rate. ``t`` in s from the start of the manoeuvre.
    """
    T1 = checked_positive("T1", T1, allow_zero=True)
    return _multiplier(t, T1, ops_of(t, T1))


def rise_multiplier_rate(t: float, T1: float) -> float:
    """1/s, the derivative of eq (12): ``m_dot = 6 tau (1 - tau) / T1`` during the rise."""
    T1 = checked_positive("T1", T1, allow_zero=True)
    xp = ops_of(t, T1)
    tau = _rise_fraction(t, T1, xp)
    rising = (tau != 0.0) & (tau != 1.0)
    return xp.where(rising, 6.0 * tau * (1.0 - tau) / xp.where(rising, T1, 1.0), 0.0)


def switching_line(e: float, e_dot: float, e_switch: float, beta: float, phi: float) -> float:
    """Eqs (19)/(21) with the dots the OCR dropped restored:

    .. math:: s = e + \\frac{|e_{switch}|}{2}\\left[\\tanh\\frac{\\dot e + \\varphi}{1-\\beta}
              + \\tanh\\frac{\\dot e - \\varphi}{1-\\beta}\\right]

    ``s = 0`` is the curve ``e = -(|e_switch|/2)[...](e_dot)``: bounded by
    ``|e_switch|``, through the origin (the bracket is odd in e_dot), and at
    ``e = -|e_switch| sgn(e_dot)`` for ``|e_dot| - phi >> 1 - beta``, where it is
    vertical. Near the origin the line is ``e_dot ~ -k e`` with slope
    ``k = (1-beta) / (|e_switch| sech^2(phi/(1-beta)))``: beta -> 1 flattens it (slow
    tracking), the deadband ``phi`` steepens it. Units: ``e``, ``e_switch`` and ``s`` in
    one unit, ``e_dot`` and ``phi`` in that unit per second.
    """
    gain = 1.0 / (1.0 - checked_unit_interval("beta", beta))
    return _line(e, e_dot, 0.5 * abs(e_switch), gain, phi, ops_of(e, e_dot, e_switch, gain, phi))


def _line(
    e: float, e_dot: float, half_switch: float, gain: float, phi: float, xp: Ops = SCALAR
) -> float:
    """Eq (21) with ``half_switch = |e_switch|/2`` and ``gain = 1/(1-beta)``, unvalidated."""
    bracket = xp.tanh((e_dot + phi) * gain) + xp.tanh((e_dot - phi) * gain)
    return e + half_switch * bracket


class SmoothSlew(ErrorFeedback):
    """The smooth law (20)-(22) and its tracking form (44)-(47), as one controller.

    Fixed targets (rest-to-rest), constant-rate targets (motion-to-rest, eqs 23-33) and
    constant-acceleration targets (eqs 34-47) use the same law: the target only changes
    ``a`` and the planned ``e_switch`` (see the module docstring).

    Departures from the printed text:

    * (44) is printed ``[-u0 + a sgn(s)] tanh(.) m + a m``, which saturates at
      ``u0 + 2a`` or ``u0 - 2a``; the text ("|u| = u0" at saturation) and (45) need
      ``-[u0 + a sgn(s)] tanh(.) m + a m``, used here. Then ``|u| < u0`` always
      (the torque is monotone in s from ``+u0`` to ``-u0`` through ``a`` at s = 0); the
      result is clamped to ``[-u0, u0]`` only to remove a floating-point ulp.
    * The rise correction of ``e_hat0`` for an accelerating target integrates the rise
      with the target torque unramped (printed (37) ramps it), and (47) is used without
      the printed factor ``(u0 - a sgn(s_p0))/u0`` on ``s_switch``: see
      :mod:`spaceslew.control.tracking`.
    * ``feedforward=False`` gives law (20) (no ``a`` terms) for any target; its zero
      crossing is at s = 0, so no (46) offset is applied, and an accelerating target is
      tracked with the steady error (48). The switch point still uses the asymmetric (43).

    Args:
        inertia: kg*m^2, design total rigid inertia I.
        max_torque: N*m, design torque limit u0.
        T1: s, rise time of m(t), eq (12); >= 0 (0: no rise).
        alpha: smoothing of the control switch, eq (11); 0 <= alpha < 1.
        beta: smoothing of the switching line, eq (19); 0 <= beta < 1.
        phi: deadband of the switching line, eq (19), >= 0, in rad/s or deg/s
            (``tanh_unit``).
        tanh_unit: "rad" or "deg", the unit of e, e_dot, s in the tanh arguments.
        feedforward: True for law (44) (tracks an accelerating target with zero steady
            error), False for law (20).
    """

    name = "smooth"

    def __init__(
        self,
        inertia: float,
        max_torque: float,
        T1: float = FIG3_SETTINGS["T1"],
        alpha: float = FIG3_SETTINGS["alpha"],
        beta: float = FIG3_SETTINGS["beta"],
        phi: float = FIG3_SETTINGS["phi"],
        tanh_unit: str = "rad",
        feedforward: bool = True,
    ) -> None:
        super().__init__(inertia, max_torque)
        self.T1 = checked_positive("T1", T1, allow_zero=True)
        self.alpha = checked_unit_interval("alpha", alpha)
        self.beta = checked_unit_interval("beta", beta)
        self.phi = checked_positive("phi", phi, allow_zero=True)
        if tanh_unit not in TANH_UNITS:
            raise ParameterError(
                f"tanh_unit must be one of {sorted(TANH_UNITS)}, got {tanh_unit!r}"
            )
        if not isinstance(feedforward, bool):
            raise ParameterError(f"feedforward must be True or False, got {feedforward!r}")
        self.tanh_unit = tanh_unit
        self.feedforward = feedforward
        self._scale = TANH_UNITS[tanh_unit]
        self._alpha_gain = 1.0 / (1.0 - self.alpha)
        self._beta_gain = 1.0 / (1.0 - self.beta)
        #: rad, set by plan: equivalent rest angle (33)/(37), switch point (43), the
        #: value of s (46) where the torque changes sign, e_switch of the line (47).
        self.rest_angle = self.switch_angle = self.switch_offset = self.line_angle = math.nan
        self._half_line = math.nan
        self._xp = SCALAR  # the namespace of the planned batch (or run)

    def settings(self) -> dict[str, float | str | bool]:
        return super().settings() | {
            "T1": self.T1,
            "alpha": self.alpha,
            "beta": self.beta,
            "phi": self.phi,
            "tanh_unit": self.tanh_unit,
            "feedforward": self.feedforward,
        }

    def _plan(self, e0: float, e_dot0: float) -> None:
        a, inertia, u0 = self.target_torque, self.inertia, self.max_torque
        self._xp = ops_of(e0, e_dot0, a, inertia, u0, self.T1, self.alpha, self.beta, self.phi)
        self._rise_divisor = self._xp.where(self.T1 > 0.0, self.T1, 1.0)
        sign = parabolic_sign(e0, e_dot0, a, inertia, u0)
        self.rest_angle = rise_corrected_rest_angle(e0, e_dot0, -u0 * sign, inertia, self.T1, a)
        self.switch_angle = switch_point(self.rest_angle, sign, a, inertia, u0)[0]
        self.switch_offset = 0.0
        if self.feedforward:
            self.switch_offset = tanh_switch_offset(self.alpha, a, u0, self._scale)
        self._use_line(
            corrected_switch_point(self.rest_angle, sign, a, inertia, u0, self.switch_offset)
        )

    def _use_line(self, angle: float) -> None:
        """Set e_switch of the line (21), rad."""
        self.line_angle = angle
        self._half_line = 0.5 * abs(angle) * self._scale

    def max_stable_step(self) -> float:
        """s, the longest control step for which the sampled law is stable at the origin.

        Near the origin (``m = 1``) the law is a PD feedback on the error with the rate
        gain ``K_d = (u0 + |a|) k^2 |e_switch| sech^2(phi/(1-beta)) / ((1-alpha)(1-beta))``
        (N*m per rad/s; ``k`` the tanh unit's scale, phi in that unit; the torque's slope
        in s is ``(u0 + a sgn(s))/(1-alpha)`` for law (44), its larger side taken, and at
        most ``u0/(1-alpha)`` for law (20), where ``a`` is left out). Held over steps
        ``dt`` on ``I e_ddot = u - a``, the linearised loop is stable (Jury) iff
        ``K_d dt / I < 2`` (the angle gain's condition ``K_p dt < 2 K_d`` then holds for
        every setting of practical interest), so this returns ``2 I / K_d``. Longer steps
        turn the slow sliding along the line into a chatter of up to ``+-u0`` at every
        step, e.g. the Fig 3 settings with ``tanh_unit="deg"`` on the default spacecraft
        (``2 I / K_d`` = 0.06 ms) at 1 kHz. Needs :meth:`plan` (it uses e_switch).
        """
        if np.any(np.isnan(self._half_line)):
            raise SimulationError(f"controller {self.name!r}: max_stable_step() before plan()")
        bias = abs(self.target_torque) if self.feedforward else 0.0
        slope = (self.max_torque + bias) * self._alpha_gain
        sech = 1.0 / np.cosh(self.phi * self._beta_gain)
        rate_gain = slope * self._scale * 2.0 * self._half_line * self._beta_gain * sech**2
        with np.errstate(divide="ignore"):
            step = np.where(rate_gain > 0.0, 2.0 * self.inertia / rate_gain, np.inf)
        return step if self._xp is ARRAY else float(step)

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        u0 = self.max_torque
        xp = self._xp
        return xp.minimum(xp.maximum(self.law_torque(tau, e, e_dot), -u0), u0)  # a rounding ulp

    def law_torque(self, tau: float, e: float, e_dot: float) -> float:
        """N*m, eqs (12), (21), (44) before the output's ulp clamp, at ``tau = t - t0`` (s)
        and error ``(e, e_dot)`` (rad, rad/s): plain float maths (called every step)."""
        xp = self._xp
        m = _multiplier(tau, self.T1, xp, self._rise_divisor)
        k = self._scale
        s = _line(k * e, k * e_dot, self._half_line, self._beta_gain, self.phi, xp)
        smoothed = xp.tanh(s * self._alpha_gain)
        if not self.feedforward:
            return -self.max_torque * smoothed * m
        a, u0 = self.target_torque, self.max_torque
        return (a - (u0 + xp.where(s >= 0.0, a, -a)) * smoothed) * m  # |u| <= u0 by (44)
