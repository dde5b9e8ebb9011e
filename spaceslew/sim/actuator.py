r"""The reaction wheel's drive: from the law's torque command to the torque on the hub.

Run once per control period, between the law and the plant (both plants hold the
torque constant over the period, a zero-order hold). With the command ``c_k`` of
period ``k`` (``[t_k, t_k + dt)``), the path of :class:`~spaceslew.params.ActuatorParams`
is, in this order:

1. deadband ``D``: ``|c| < D`` gives 0;
2. quantisation ``q``: ``q * rint(c / q)`` (halves to even);
3. saturation at the spacecraft's ``max_torque`` ``u0``: clip to ``[-u0, u0]``;
4. rate limit ``R``: the command reaches ``r_k = clip(c, r_{k-1} - R dt, r_{k-1} + R dt)``
   by a continuous ramp at ``R`` from ``r_{k-1}``, lasting ``s = |r_k - r_{k-1}| / R <=
   dt``, then holds it (a slew-rate limit inside the period, not a staircase);
5. motor lag ``tau``: the motor torque ``x`` obeys ``tau x' = r(t) - x`` within the
   period, ``r(t)`` the ramp and hold of step 4; the state advances exactly (without a
   rate limit ``x_{k+1} = r_k + (x_k - r_k) a``, ``a = exp(-dt/tau)``; with one, the
   ramp's closed form, :func:`_ramp_lag`), and the plant is given the period's exact mean
   torque (without a ramp ``m_k = r_k + (x_k - r_k) (tau/dt)(1 - a)``; with one and no
   lag, ``r_k - (r_k - r_{k-1}) s / (2 dt)``), so the angular impulse of every period is
   exact (the residual is the intra-period shape, see below);
6. wheel speed limit ``W`` (relative to the hub, speed ``psi_dot`` at ``t_k``): at
   ``|psi_dot| >= W`` a torque that would spin the wheel faster in that direction
   (``psi_dot * m_k < 0``: the wheel is driven by ``-u``) is 0 for the period.

Friction of the wheel's bearing, between the wheel and the hub: with the wheel's speed
``psi_dot`` relative to the hub at ``t_k``, the hub feels ``+f`` and the wheel ``-f`` over
the period (held, as the torque is),

.. math:: f = c_v \dot\psi + T_c \operatorname{clip}(\dot\psi / \omega_c, -1, 1),
          \qquad \omega_c = T_c\, dt / J_w,

``T_c`` the Coulomb and ``c_v`` the viscous friction. At zero speed the Coulomb term is
linear within ``omega_c``, the relative speed a full Coulomb torque stops in one period:
a sampled ``T_c sgn(psi_dot)`` would reverse a slow wheel every period and chatter, this
one stops it (deadbeat to within ``J_w / I``) and a wheel at rest relative to the hub feels
none; a motor torque below ``T_c`` then turns the wheel by at most ``|u| dt / J_w`` a period
before the friction takes it back (a stiction approximation; no breakaway peak is
modelled). The speed limit gates the motor's torque only; friction always acts. The
viscous term is explicit: ``c_v dt / J_w`` must stay below :data:`MAX_VISCOUS_STEP`. The
plants apply ``f`` besides the motor torque (the modal plants to the hub and their tracked
wheel; MuJoCo as the generalised force ``-f`` on the ``wheel_spin`` joint, an internal
torque between the wheel and the hub, so the motor's clamp at ``max_torque`` does not cut
it): the wheel's angular momentum changes by ``-(u_k + f_k) dt`` a period exactly.

Intra-period error of step 5: the plant gets the constant ``m_k`` instead of the
exponential ``r_k + (x_k - r_k) e^(-t/tau)``. Impulse and the lag state at the samples
are exact; the first moment of the torque is not, so a rigid body's angle at ``t_{k+1}``
is off by ``(x_k - r_k) dt^3 / (12 tau I)`` to leading order in ``dt/tau``, summing to
``|x_0 - r| dt^2 / (12 I)`` over a whole lag transient (1/6 of the angle of a single
step of the same size held for one period). The flexible modes see the same mean.

The speed limit is sampled: within one period the wheel can pass ``W`` by at most
``u0 dt (1/J_w + 1/I)`` (rigid body, ``I`` the structure's inertia; the hub rate's
flexible oscillation adds to the relative speed), then the next period's torque in that
direction is 0.

One implementation for one run (Python floats, a few dozen operations per step) and for
a batch of runs (``(nsim,)`` arrays, per-run parameters), written against the maths
namespaces of :mod:`spaceslew.control.arrays`. An ideal actuator
(:attr:`ActuatorParams.is_ideal`) has no drive at all (:func:`build_drive` gives None):
the plants then apply the command as they always have.

:class:`WheelTracker` is the wheel of the modal plants, which have none: its absolute
rate ``omega_w = theta_dot + psi_dot`` follows ``J_w omega_w' = -u`` exactly from each
period's applied torque (the hub feels ``+u``, :func:`spaceslew.models.mjcf.add_wheel`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.control.arrays import ops_of
from spaceslew.errors import ParameterError
from spaceslew.params import IDEAL_HARDWARE, ActuatorParams

__all__ = [
    "IDEAL_ACTUATOR",
    "Drive",
    "DriveCoefficients",
    "DriveState",
    "WheelTracker",
    "build_batch_drive",
    "build_drive",
    "check_friction",
    "drive_step",
    "friction_torque",
]

#: The paper's ideal torque source, ``IDEAL_HARDWARE.actuator`` (no drive; the default
#: wheel at rest).
IDEAL_ACTUATOR = IDEAL_HARDWARE.actuator
#: Largest ``c_v dt / J_w`` of the explicit viscous friction (its per-period speed factor
#: stays within (-1, 1) with the Coulomb zone's deadbeat term beside it).
MAX_VISCOUS_STEP = 0.5


@dataclass(frozen=True)
class DriveCoefficients:
    """The per-period constants of the drive (floats for one run, ``(nsim,)`` arrays
    for a batch).

    Attributes:
        deadband: N*m (0: none).
        quantum: N*m (0: continuous).
        divisor: N*m, ``quantum``, or 1 where it is 0 (keeps both branches finite).
        max_torque: N*m, the saturation (inf for an ideal run of a mixed batch).
        max_step: N*m, ``max_torque_rate * dt`` (inf: no rate limit).
        decay: 1, ``exp(-dt/tau)`` (0: no lag).
        mean_weight: 1, ``(tau/dt)(1 - exp(-dt/tau))`` (0: no lag).
        speed_limit: rad/s (inf: none).
        ramped: whether the rate limit ramps (a finite ``max_torque_rate``).
        rate: N*m/s, ``max_torque_rate``, or 1 where there is none (finite).
        lag: s, ``tau``, or 1 where there is no lag (finite); ``lagged`` says which.
        lagged: whether the motor lags.
        dt: s, the control period.
        coulomb: N*m, ``T_c`` (0: none).
        viscous: N*m*s/rad, ``c_v`` (0: none).
        stop_speed: rad/s, ``omega_c = T_c dt / J_w``, or 1 where ``T_c`` is 0.
    """

    deadband: Any
    quantum: Any
    divisor: Any
    max_torque: Any
    max_step: Any
    decay: Any
    mean_weight: Any
    speed_limit: Any
    ramped: Any = False
    rate: Any = 1.0
    lag: Any = 1.0
    lagged: Any = False
    dt: Any = 1.0
    coulomb: Any = 0.0
    viscous: Any = 0.0
    stop_speed: Any = 1.0


def _run_coefficients(
    actuator: ActuatorParams, max_torque: float, dt: float, wheel_inertia: float | None
) -> tuple:
    """The :class:`DriveCoefficients` fields of one run (control period ``dt`` s, the
    wheel's spin inertia ``wheel_inertia`` kg*m^2, needed with friction)."""
    if actuator.is_ideal:  # a pass-through (only an ideal run of a mixed batch gets here)
        return (0.0, 0.0, 1.0, math.inf, math.inf, 0.0, 0.0, math.inf, False, 1.0, 1.0,
                False, dt, 0.0, 0.0, 1.0)  # fmt: skip
    tau = actuator.motor_time_constant
    decay = math.exp(-dt / tau) if tau else 0.0
    mean_weight = -math.expm1(-dt / tau) * tau / dt if tau else 0.0
    rate = actuator.max_torque_rate
    coulomb, viscous = check_friction(actuator, dt, wheel_inertia)
    stop_speed = coulomb * dt / wheel_inertia if coulomb and wheel_inertia else 1.0
    return (
        actuator.deadband,
        actuator.torque_quantum,
        actuator.torque_quantum or 1.0,
        max_torque,
        rate * dt if rate else math.inf,
        decay,
        mean_weight,
        actuator.max_wheel_speed or math.inf,
        bool(rate),
        rate or 1.0,
        tau or 1.0,
        bool(tau),
        dt,
        coulomb,
        viscous,
        stop_speed,
    )


def check_friction(actuator: ActuatorParams, dt: float, wheel_inertia: float | None) -> tuple:
    """(T_c N*m, c_v N*m*s/rad) of ``actuator``, checked against the wheel's spin inertia
    (kg*m^2) at the control period ``dt`` (s): ``c_v dt / J_w`` below
    :data:`MAX_VISCOUS_STEP` (module docstring); else ParameterError."""
    if not actuator.has_friction:
        return 0.0, 0.0
    if wheel_inertia is None or wheel_inertia <= 0.0:
        raise ParameterError(
            f"wheel friction needs the wheel's spin inertia, got {wheel_inertia!r}"
        )
    step = actuator.viscous_friction * dt / wheel_inertia
    if step >= MAX_VISCOUS_STEP:
        raise ParameterError(
            f"viscous_friction = {actuator.viscous_friction!r} N*m*s/rad is too large for "
            f"the control period {dt!r} s and wheel inertia {wheel_inertia!r} kg*m^2: "
            f"c_v dt / J_w = {step:.3g} must be < {MAX_VISCOUS_STEP}"
        )
    return actuator.coulomb_friction, actuator.viscous_friction


@dataclass(frozen=True)
class DriveState:
    """The drive between periods: ``command`` (N*m) the rate limiter's last output,
    ``torque`` (N*m) the motor torque (lag state) at the period's start."""

    command: Any
    torque: Any


def drive_step(
    c: DriveCoefficients, state: DriveState, command: Any, wheel_speed: Any
) -> tuple[Any, DriveState]:
    """``(applied torque N*m, next state)`` of one period (module docstring, steps 1-6)
    for the law's ``command`` (N*m) and the wheel's speed relative to the hub (rad/s)."""
    xp = ops_of(command, wheel_speed, c.max_torque)
    u = xp.where(xp.abs(command) < c.deadband, 0.0, command)
    u = xp.where(c.quantum > 0.0, c.quantum * xp.rint(u / c.divisor), u)
    u = xp.minimum(xp.maximum(u, -c.max_torque), c.max_torque)
    last = state.command
    u = xp.minimum(xp.maximum(u, last - c.max_step), last + c.max_step)
    gap = state.torque - u
    mean, torque = u + gap * c.mean_weight, u + gap * c.decay
    if _any(c.ramped):
        ramp_mean, ramp_torque = _ramp_lag(c, xp, state.torque, last, u)
        mean = xp.where(c.ramped, ramp_mean, mean)
        torque = xp.where(c.ramped, ramp_torque, torque)
    spins_up = (wheel_speed * mean < 0.0) & (xp.abs(wheel_speed) >= c.speed_limit)
    return xp.where(spins_up, 0.0, mean), DriveState(u, torque)


def _any(flags: Any) -> bool:
    return bool(np.any(flags))


def _exp(x: Any) -> Any:
    return math.exp(x) if isinstance(x, float) else np.exp(x)


def _ramp_lag(c: DriveCoefficients, xp: Any, x0: Any, r0: Any, r1: Any) -> tuple[Any, Any]:
    """(mean N*m, end N*m) of the motor torque over a period whose command ramps at ``R``
    from ``r0`` to ``r1`` (in ``s = |r1 - r0| / R <= dt``) and then holds, from the motor
    torque ``x0``: the exact solution of ``tau x' = r(t) - x`` (without a lag, ``x = r``).
    """
    delta = r1 - r0
    s = xp.minimum(xp.abs(delta) / c.rate, c.dt)
    slope = xp.sgn(delta) * c.rate  # N*m/s, the ramp's
    tau, dt = c.lag, c.dt
    free = x0 - r0 + slope * tau  # the homogeneous part's amplitude during the ramp
    e_ramp, e_hold = _exp(-s / tau), _exp(-(dt - s) / tau)
    at_s = r1 - slope * tau + free * e_ramp
    during = r0 * s + slope * s * s / 2.0 - slope * tau * s + free * tau * (1.0 - e_ramp)
    after = r1 * (dt - s) + (at_s - r1) * tau * (1.0 - e_hold)
    lag_mean, lag_end = (during + after) / dt, r1 + (at_s - r1) * e_hold
    ramp_mean = r1 - delta * s / (2.0 * dt)
    return xp.where(c.lagged, lag_mean, ramp_mean), xp.where(c.lagged, lag_end, r1)


def friction_torque(c: DriveCoefficients, wheel_speed: Any) -> Any:
    """N*m, the bearing friction ``f`` on the hub (``-f`` on the wheel) at the wheel's
    speed relative to the hub (rad/s): ``c_v psi_dot + T_c clip(psi_dot / omega_c, -1,
    1)`` (module docstring)."""
    xp = ops_of(wheel_speed, c.coulomb)
    coulomb = c.coulomb * xp.minimum(xp.maximum(wheel_speed / c.stop_speed, -1.0), 1.0)
    return c.viscous * wheel_speed + coulomb


class Drive:
    """The stateful drive of one run or of a batch (:func:`drive_step` each period), and
    its wheel's bearing friction (:func:`friction_torque`)."""

    def __init__(self, coefficients: DriveCoefficients, zero: Any) -> None:
        self.coefficients = coefficients
        self._zero = zero
        self.has_friction = _any(coefficients.coulomb) or _any(coefficients.viscous)
        self.reset()

    def reset(self) -> None:
        """t = 0: no command held, the motor torque 0, no friction yet."""
        self.state = DriveState(self._zero, self._zero)
        self.friction = self._zero

    def preview(self, command: Any, wheel_speed: Any) -> Any:
        """N*m, the torque :meth:`step` would apply now (the state is left as it is)."""
        return drive_step(self.coefficients, self.state, command, wheel_speed)[0]

    def step(self, command: Any, wheel_speed: Any) -> Any:
        """N*m, the motor torque applied over the period starting now; advances the state
        and sets :attr:`friction`, the bearing's torque on the hub over the period."""
        applied, self.state = drive_step(self.coefficients, self.state, command, wheel_speed)
        if self.has_friction:
            self.friction = friction_torque(self.coefficients, wheel_speed)
        return applied

    def on_hub(self, applied: Any) -> Any:
        """N*m, the torque on the hub (and, reversed, on the wheel) over the period:
        ``applied`` (from :meth:`step`) plus the friction."""
        return applied + self.friction if self.has_friction else applied


def build_drive(
    actuator: ActuatorParams,
    max_torque: float,
    control_dt: float,
    wheel_inertia: float | None = None,
) -> Drive | None:
    """The drive of one run (floats), or None for an ideal actuator (bypassed).

    Args:
        actuator: the ``[actuator]`` parameters.
        max_torque: N*m, the spacecraft's torque limit u0.
        control_dt: s, the control period.
        wheel_inertia: kg*m^2, the wheel's spin inertia (needed with friction).
    """
    if actuator.is_ideal:
        return None
    fields = _run_coefficients(actuator, max_torque, control_dt, wheel_inertia)
    return Drive(DriveCoefficients(*fields), 0.0)


def build_batch_drive(
    actuators: Sequence[ActuatorParams],
    max_torque: Sequence[float],
    control_dt: float,
    wheel_inertia: Sequence[float] | None = None,
) -> Drive | None:
    """The drive of a batch (``(nsim,)`` arrays, run ``i`` with ``actuators[i]``,
    ``max_torque[i]`` N*m and ``wheel_inertia[i]`` kg*m^2), or None when every run's
    actuator is ideal. An ideal run of a mixed batch passes its command through unchanged."""
    if all(a.is_ideal for a in actuators):
        return None
    inertias = list(wheel_inertia) if wheel_inertia is not None else [None] * len(actuators)
    rows = [
        _run_coefficients(a, float(u0), control_dt, j)
        for a, u0, j in zip(actuators, max_torque, inertias, strict=True)
    ]
    columns = (np.array(column) for column in zip(*rows, strict=True))
    return Drive(DriveCoefficients(*columns), np.zeros(len(rows)))


class WheelTracker:
    """The wheel of a plant that has none (the modal plants), exact at the samples.

    The wheel's absolute rate ``omega_w`` (rad/s) falls by ``u dt / J_w`` over a period
    of applied torque ``u``; its speed relative to the hub is ``omega_w - theta_dot``.
    Floats for one run, ``(nsim,)`` arrays for a batch.

    Args:
        spin_inertia: kg*m^2, ``J_w``.
        initial_speed: rad/s, relative to the hub at t = 0.
        control_dt: s.
    """

    def __init__(self, spin_inertia: Any, initial_speed: Any, control_dt: float) -> None:
        self._rate_per_torque = control_dt / spin_inertia  # rad/s per N*m held a period
        self._initial = initial_speed
        self.absolute = initial_speed

    def reset(self, hub_rate: Any) -> None:
        """t = 0 with the hub turning at ``hub_rate`` (rad/s)."""
        self.absolute = self._initial + hub_rate

    def advance(self, torque: Any) -> None:
        """One period of ``torque`` (N*m) on the hub, ``-torque`` on the wheel."""
        self.absolute = self.absolute - torque * self._rate_per_torque

    def speed(self, hub_rate: Any) -> Any:
        """rad/s, the wheel's speed relative to a hub turning at ``hub_rate`` (rad/s)."""
        return self.absolute - hub_rate
