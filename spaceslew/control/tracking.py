"""Target tracking maths: motion-to-rest conversion and the accelerating target (eqs 23-48).

Pure functions in SI units (rad, rad/s, N*m, kg*m^2, s), shared by the bang-bang
(:mod:`spaceslew.control.rigid`) and the smooth law (:mod:`spaceslew.control.smooth`).
Each takes floats (one run) or numpy arrays of shape ``(nsim,)`` (a batch, element by
element), through the namespaces of :mod:`spaceslew.control.arrays`.

Notation. The error is ``e = theta - theta_target`` (eq 23) and the rigid body obeys
(eq 26)

.. math:: I \\ddot e = u - a, \\qquad a = I \\ddot\\theta_{target},

so a target of constant acceleration acts on the error like a constant torque ``a``
("target torque", N*m) and the bounds on the torque that moves the error become
asymmetric (eq before 34): ``u_min = -u0 - a``, ``u_max = u0 - a``. The OCR writes
``theta_ddot_target`` as ``(theta_dot - e_dot)``, ``(theta - e_ddot)`` and similar; all of
them are ``a / I`` here. A fixed or constant-rate target is the case ``a = 0``.

``sign`` below is ``sgn(s_p0)`` of eq (36): +1 if the first arc must push the error
negative (torque ``-u0``), -1 if positive. ``u1`` and ``u2`` (eq 39) are the torques on
the error (``u - a``) on the first and the second arc of the time-optimal manoeuvre.

Departures from the printed paper, each derived below and checked by simulation of the
rigid body in ``tests/test_control_tracking.py``:

* eq (37): the paper applies the rise-time correction (33) to the net torque
  ``u1 = -u0 sgn(s_p0) - a``, i.e. as if the target's acceleration also rose as m(t).
  It does not: during the rise the smooth law's torque is ``-u0 sgn(s) m(t)`` and the
  target keeps accelerating, ``I e_ddot = -u0 sgn(s) m(t) - a``.
  :func:`rise_end_state` and :func:`rise_corrected_rest_angle` integrate that exactly;
  with ``a = 0`` they are the paper's (31)-(33). Fig 6 case (T1 = 0.35 s): integrated
  ``e_hat0`` = -57.144 deg, printed (37) -57.397 deg.
* eq (44) as printed, ``[-u0 + a sgn(s)] tanh(.) m + a m``, gives ``|u| = u0 - 2a`` or
  ``u0 + 2a`` at saturation, contradicting the text ("|u| = u0") and eq (45). The law is
  ``u = -[u0 + a sgn(s)] tanh(s/(1-alpha)) m + a m`` (see ``smooth.py``); (45), (46) and
  (48) are consistent with that reading and are implemented as printed.
* eq (47): the paper scales the tanh offset by ``(u0 - a sgn(s_p0))/u0``. On the vertical
  part of the switching line ``s = e + |e_switch| sgn(e_dot)`` exactly, so the torque
  changes sign at ``e = s_switch - |e_switch| sgn(e_dot)``; putting that at the switch
  point (43) needs the offset unscaled: ``e_line = e_switch(43) - s_switch``
  (:func:`corrected_switch_point`). Fig 6 case, Fig 3 settings (rad), 1 kHz: the torque
  changes sign at -13.281 deg against -13.279 deg of (43), manoeuvre time 7.3 s
  (t_min 5.43 s); with the printed factor at -14.063 deg and 32.3 s; without (47) at
  -11.835 deg and 33.8 s (``scripts/control_law_study.py``).
"""

from __future__ import annotations

import math

import numpy as np

from spaceslew.control.arrays import Ops, checked_unit_interval, ops_of
from spaceslew.errors import UnreachableTargetError, require_in_unit_interval, require_positive


def target_torque(inertia: float, acceleration: float, max_torque: float) -> float:
    """N*m, ``a = I theta_ddot_target`` (eq 26), refused if the body cannot keep up.

    Raises:
        UnreachableTargetError: if ``|I theta_ddot_target| >= u0``: one of the error's
            torque bounds (eq before 34) would then be 0 or of the wrong sign, so the
            error could not be driven both ways, nor the target followed with a margin.
    """
    torque = inertia * acceleration
    reachable = abs(torque) < max_torque
    if not ops_of(reachable).all(reachable):
        where = ""
        if isinstance(reachable, np.ndarray):
            i = int(np.flatnonzero(~reachable)[0])
            where = f" (run {i})"
            inertia, acceleration, max_torque, torque = (
                np.broadcast_to(v, reachable.shape)[i]
                for v in (inertia, acceleration, max_torque, torque)
            )
        raise UnreachableTargetError(
            f"target acceleration {acceleration!r} rad/s^2{where} needs |I*a| = "
            f"{abs(torque)!r} N*m (I = {inertia!r} kg*m^2) to follow, which must be < "
            f"u0 = {max_torque!r} N*m"
        )
    return torque


def asymmetric_bounds(target: float, max_torque: float) -> tuple[float, float]:
    """N*m, ``(u_min, u_max) = (-u0 - a, u0 - a)``: bounds on ``I e_ddot`` (eq before 34)."""
    return -max_torque - target, max_torque - target


def arc_torques(
    sign: float, target: float, max_torque: float, xp: Ops | None = None
) -> tuple[float, float]:
    """N*m, ``(u1, u2)`` of eq (39): the torque on the error on each arc.

    .. math:: u_1 = -u_0\\,\\mathrm{sgn}(s_{p0}) - a, \\qquad u_2 = u_0\\,\\mathrm{sgn}(s_{p0}) - a
    """
    u_min, u_max = asymmetric_bounds(target, max_torque)
    where = (xp or ops_of(sign, target, max_torque)).where
    return where(sign > 0, u_min, u_max), where(sign > 0, u_max, u_min)


def parabolic_switching_function(
    e: float,
    e_dot: float,
    target: float,
    inertia: float,
    max_torque: float,
    xp: Ops | None = None,
) -> float:
    """rad, the parabolic switching function s_p of eqs (8), (34) and (36).

    .. math:: s_p = e + \\frac{I \\dot e |\\dot e|}{2 [u_0 + a\\,\\mathrm{sgn}(\\dot e)]}

    ``s_p = 0`` is the pair of saturated arcs that end at the origin (``e_dot > 0`` arrives
    under ``u_min``, ``e_dot < 0`` under ``u_max``); with ``a = 0`` it is eq (8).
    """
    sgn = (xp or ops_of(e, e_dot, target, inertia, max_torque)).sgn
    return e + inertia * e_dot * abs(e_dot) / (2.0 * (max_torque + target * sgn(e_dot)))


def parabolic_sign(
    e0: float,
    e_dot0: float,
    target: float,
    inertia: float,
    max_torque: float,
    xp: Ops | None = None,
) -> float:
    """``sgn(s_p0)`` of eqs (35)-(36), never 0.

    On the curve (``s_p0 = 0``) the first arc has zero length and the state is on the arc
    of ``u2``; returning ``-sgn(e_dot0)`` makes ``u2`` that arc's torque. At the origin
    the choice does not matter (every switch point is 0); +1 is returned.
    """
    s_p0 = parabolic_switching_function(e0, e_dot0, target, inertia, max_torque, xp)
    xp = xp or ops_of(s_p0, e_dot0)
    on_curve = xp.where(e_dot0 != 0.0, -xp.sgn(e_dot0), 1.0)
    return xp.where(s_p0 != 0.0, xp.sgn(s_p0), on_curve)


def equivalent_rest_angle(e0: float, e_dot0: float, u: float, inertia: float) -> float:
    """rad, eq (28): where the arc of constant torque ``u`` through ``(e0, e_dot0)``
    crosses ``e_dot = 0``.

    .. math:: \\hat e_0 = e_0 - \\frac{I}{2u} \\dot e_0^2

    From eq (27): on an arc of constant ``I e_ddot = u``, ``e - I e_dot^2/(2u)`` is
    constant. ``u`` is the torque on the error on the first arc (``u1`` of eq 39), so
    the motion-to-rest problem becomes rest-to-rest from ``e_hat0``.
    """
    return e0 - inertia * e_dot0**2 / (2.0 * u)


def rise_end_state(
    e0: float, e_dot0: float, u: float, inertia: float, T1: float, target: float = 0.0
) -> tuple[float, float]:
    """``(e(T1), e_dot(T1))`` (rad, rad/s) after the rise of eqs (30)-(32).

    The torque rises as ``u m(t)`` (eq 12) while the target torque ``a`` acts in full:

    .. math::
        I \\ddot e = u\\, m(t) - a, \\qquad
        \\dot e(T_1) = \\dot e_0 + \\frac{u T_1}{2 I} - \\frac{a T_1}{I}, \\qquad
        e(T_1) = e_0 + \\dot e_0 T_1 + \\frac{3 u T_1^2}{20 I} - \\frac{a T_1^2}{2 I}

    using ``int_0^T1 m dt = T1/2`` and ``int_0^T1 (T1 - t) m dt = 3 T1^2/20``. With
    ``a = 0`` these are eqs (31)-(32) as printed.
    """
    rate = e_dot0 + (0.5 * u - target) * T1 / inertia
    angle = e0 + e_dot0 * T1 + (0.15 * u - 0.5 * target) * T1**2 / inertia
    return angle, rate


def rise_corrected_rest_angle(
    e0: float, e_dot0: float, u: float, inertia: float, T1: float, target: float = 0.0
) -> float:
    """rad, eqs (33) and (37): the equivalent rest angle (28) of the state after the rise.

    ``u`` is the saturated torque ``-u0 sgn(s_p0)`` the rise ramps up to; the first arc's
    torque on the error is then ``u - a``. With ``a = 0``:

    .. math::
        \\hat e_0 = e_0 - \\frac{I}{2u} \\dot e_0^2 + \\frac{T_1 \\dot e_0}{2}
                    + \\frac{u T_1^2}{40 I}  \\qquad (33)

    With ``a != 0`` this departs from the printed eq (37), which ramps the target torque
    too (see the module docstring). It assumes the rise ends before the switch
    (``T1 < t1``) and that the torque saturates once ``m = 1``.
    """
    angle, rate = rise_end_state(e0, e_dot0, u, inertia, T1, target)
    return equivalent_rest_angle(angle, rate, u - target, inertia)


def switch_point(
    e_hat0: float,
    sign: float,
    target: float,
    inertia: float,
    max_torque: float,
    xp: Ops | None = None,
) -> tuple[float, float]:
    """``(e_switch, e_dot_switch)`` (rad, rad/s), eqs (42)-(43) (and (29) for ``a = 0``).

    The first arc through ``(e_hat0, 0)`` under ``u1`` meets the last arc into the origin
    under ``u2``:

    .. math::
        \\dot e_{switch}^2 = \\frac{2 \\hat e_0}{I} \\frac{u_1 u_2}{u_1 - u_2}, \\qquad
        e_{switch} = \\hat e_0 \\frac{u_1}{u_1 - u_2}
                   = \\frac{\\hat e_0}{2} \\frac{u_0 + a\\,\\mathrm{sgn}(s_{p0})}{u_0}

    ``e_dot_switch`` has the sign of the motion towards the origin, ``-sgn(e_hat0)``.
    """
    u1, u2 = arc_torques(sign, target, max_torque, xp)
    xp = xp or ops_of(e_hat0, u1, inertia)
    ratio = u1 / (u1 - u2)
    rate_squared = 2.0 * e_hat0 * u1 * u2 / (inertia * (u1 - u2))
    return e_hat0 * ratio, -xp.sgn(e_hat0) * xp.sqrt(xp.maximum(rate_squared, 0.0))


def tanh_switch_offset(
    alpha: float, target: float, max_torque: float, tanh_scale: float = 1.0
) -> float:
    """rad, eq (46): the value of s at which law (44)'s torque changes sign.

    Law (44) gives ``u = a - (u0 + a sgn(s)) tanh(k s/(1 - alpha))`` once ``m = 1``;
    ``u = 0`` is eq (45), whose root has the sign of ``a``:

    .. math::
        s_{switch} = \\frac{1-\\alpha}{2k}
            \\ln\\frac{u_0 + a[\\mathrm{sgn}(s)+1]}{u_0 + a[\\mathrm{sgn}(s)-1]}
          = \\mathrm{sgn}(a) \\frac{1-\\alpha}{2k} \\ln\\left(1 + \\frac{2|a|}{u_0}\\right)

    with ``sgn(s) = sgn(a)`` at the root. ``k = tanh_scale`` converts rad to the unit s
    enters the tanh in (1 for rad, 180/pi for deg); the result is in rad.
    """
    checked_unit_interval("alpha", alpha)
    require_positive("tanh_scale", tanh_scale)
    xp = ops_of(alpha, target, max_torque)
    magnitude = 0.5 * (1.0 - alpha) * xp.log1p(2.0 * abs(target) / max_torque) / tanh_scale
    return xp.sgn(target) * magnitude


def corrected_switch_point(
    e_hat0: float,
    sign: float,
    target: float,
    inertia: float,
    max_torque: float,
    s_switch: float,
) -> float:
    """rad, eq (47) as derived here: the ``e_switch`` to put in the switching line (21).

    On the vertical part of the line, ``s = e + |e_line| sgn(e_dot)``; the torque of (44)
    changes sign at ``s = s_switch`` (46), i.e. at ``e = s_switch - |e_line| sgn(e_dot)``.
    For that to be the switch point (43), with ``sgn(e_dot) = -sgn(e_hat0)``:

    .. math:: e_{line} = e_{switch}^{(43)} - s_{switch}

    The printed (47) multiplies ``s_switch`` by ``(u0 - a sgn(s_p0))/u0``; with that factor
    the sign change lands ``s_switch a sgn(s_p0)/u0`` away from (43) (measured in the
    tests).
    """
    e_switch, _ = switch_point(e_hat0, sign, target, inertia, max_torque)
    return e_switch - s_switch


def steady_state_error(
    alpha: float, target: float, max_torque: float, tanh_scale: float = 1.0
) -> float:
    """rad, eq (48): the error at which law (20) (no feedforward) holds the torque ``a``.

    At rest on the line ``s = e`` (``e_dot = 0``, the two tanh terms of (21) cancel) and
    ``-u0 tanh(k e/(1-alpha)) = a`` gives

    .. math:: e(\\infty) = \\frac{1-\\alpha}{2k} \\ln\\frac{u_0 - a}{u_0 + a}

    (``k = tanh_scale`` as in :func:`tanh_switch_offset`; result in rad).
    """
    require_in_unit_interval("alpha", alpha)
    require_positive("tanh_scale", tanh_scale)
    if not abs(target) < require_positive("max_torque", max_torque):
        raise UnreachableTargetError(
            f"steady state needs |I a_target| < u0: got |{target!r}| N*m >= u0 = "
            f"{max_torque!r} N*m"
        )
    ratio = (max_torque - target) / (max_torque + target)
    return 0.5 * (1.0 - alpha) * math.log(ratio) / tanh_scale
