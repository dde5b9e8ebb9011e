"""The controller interface: hub measurement, target motion, the Controller protocol.

A controller is configured from design values (the total rigid inertia ``I`` about the
slew axis and the torque limit ``u0``) and its own settings, then ``plan(t0, measurement,
target)`` is called once and ``controller(t, measurement) -> torque`` at every control
step. It forms the error ``e = theta - theta_target(t)``, ``e_dot`` (eqs 23-24) from the
hub's rigid-body measurement and the target's known motion; it never sees modal
coordinates.

Batches. Every field below (the measurement's angle and rate, the target's angle, rate
and acceleration, a law's design values and settings, the time) may be a numpy array of
shape ``(nsim,)`` instead of a float: the law then evaluates the whole batch at once,
element by element, with the same arithmetic (:mod:`spaceslew.control.arrays`), and
returns an ``(nsim,)`` torque. Floats and arrays mix (a nominal design for every run,
each run's own initial error).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from spaceslew.control.arrays import checked_finite, checked_positive, ops_of
from spaceslew.control.tracking import target_torque
from spaceslew.errors import NotAtRestError, ParameterError, SimulationError

#: s, default control period (1 kHz: the rate of the paper-style continuous control).
DEFAULT_CONTROL_DT = 1e-3
#: rad/s, the largest measured initial error rate a rest-to-rest law takes for rest: the
#: settling rule's rate tolerance (0.05 deg/s, ``spaceslew.sim.results``), so that a gyro's
#: noise on a spacecraft at rest does not refuse the slew.
REST_RATE_TOL = math.radians(0.05)
#: The probability that a spacecraft at rest is refused for its gyro's noise.
REST_FALSE_ALARM = 1e-6
#: The two-sided normal quantile of :data:`REST_FALSE_ALARM`
#: (``scipy.stats.norm.isf(REST_FALSE_ALARM / 2)``).
REST_FALSE_ALARM_SIGMAS = 4.891638475698591


@dataclass(frozen=True)
class Measurement:
    """The hub's rigid-body state: ``angle`` (rad) and ``rate`` (rad/s) about the slew axis
    (floats, or ``(nsim,)`` arrays for a batch).

    Not validated on construction (one is built per control step); controllers check
    finiteness when called.
    """

    angle: float
    rate: float


@dataclass(frozen=True)
class ModalMeasurement(Measurement):
    """A hub measurement that also carries modal coordinates (privileged information).

    Attributes:
        eta: kg^0.5*m, mass-normalised modal displacements of the modes of the design
            model, rigid mode first (as :mod:`spaceslew.reference.modal`).
        eta_dot: kg^0.5*m/s, their rates.
    """

    eta: tuple[float, ...]
    eta_dot: tuple[float, ...]

    @classmethod
    def of(cls, measurement: Measurement, eta: Any, eta_dot: Any) -> ModalMeasurement:
        """``measurement`` with the modal coordinates ``eta``, ``eta_dot`` attached."""
        return cls(
            measurement.angle,
            measurement.rate,
            tuple(float(v) for v in eta),
            tuple(float(v) for v in eta_dot),
        )


@dataclass(frozen=True)
class Target:
    """A target moving with constant acceleration about the slew axis.

    Attributes:
        angle: rad, target angle at t = 0 s.
        rate: rad/s, target rate at t = 0 s.
        acceleration: rad/s^2, constant target acceleration.
    """

    angle: float = 0.0
    rate: float = 0.0
    acceleration: float = 0.0

    def __post_init__(self) -> None:
        for name in ("angle", "rate", "acceleration"):
            value = checked_finite(f"target {name}", getattr(self, name))
            object.__setattr__(self, name, value)

    @classmethod
    def fixed(cls, angle: float = 0.0) -> Target:
        """A target at rest at ``angle`` (rad)."""
        return cls(angle=angle)

    @classmethod
    def constant_rate(cls, angle: float, rate: float) -> Target:
        """A target at ``angle`` (rad) at t = 0 moving at ``rate`` (rad/s)."""
        return cls(angle=angle, rate=rate)

    @classmethod
    def constant_acceleration(cls, angle: float, rate: float, acceleration: float) -> Target:
        """A target at ``angle`` (rad), ``rate`` (rad/s) at t = 0, accelerating (rad/s^2)."""
        return cls(angle=angle, rate=rate, acceleration=acceleration)

    @property
    def kind(self) -> str:
        """``"fixed"``, ``"constant_rate"`` or ``"constant_acceleration"`` (of a batch:
        the most general kind among its runs)."""
        if np.any(self.acceleration != 0.0):
            return "constant_acceleration"
        return "constant_rate" if np.any(self.rate != 0.0) else "fixed"

    def state(self, t: float) -> tuple[float, float, float]:
        """(angle rad, rate rad/s, acceleration rad/s^2) of the target at time ``t`` s."""
        rate = self.rate + self.acceleration * t
        angle = self.angle + (self.rate + 0.5 * self.acceleration * t) * t
        return angle, rate, self.acceleration


@runtime_checkable
class Controller(Protocol):
    """What the closed loop calls: ``plan`` once, then ``__call__`` every control step.

    Capabilities a law declares (class attributes):

    * ``needs_modal_state``: the law reads privileged modal coordinates, so the loop hands
      it a :class:`ModalMeasurement` (the LQR baseline only); ``False`` for every
      hub-only law.
    """

    name: str
    needs_modal_state: bool

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        """Prepare a manoeuvre that starts at ``t0`` s from ``measurement`` to ``target``."""
        ...

    def __call__(self, t: float, measurement: Measurement) -> float:
        """N*m, the hub torque to hold over the next control step."""
        ...

    def settings(self) -> dict[str, float | str | bool]:
        """Every design setting (including ``inertia`` and ``max_torque``), for metadata."""
        ...


def keyword_defaults(constructor: Callable[..., Any], *exclude: str) -> dict[str, Any]:
    """``{name: default}`` of the keywords ``constructor`` (a class or function) takes,
    without ``exclude`` (the design values it is built from, the control period): a law's
    settings and their defaults, read from the signature that takes them
    (``inspect.Parameter.empty`` for a keyword without a default)."""
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    parameters = inspect.signature(constructor).parameters.values()
    return {p.name: p.default for p in parameters if p.kind in kinds and p.name not in exclude}


def keyword_settings(constructor: Callable[..., Any], *exclude: str) -> frozenset[str]:
    """The names of :func:`keyword_defaults`."""
    return frozenset(keyword_defaults(constructor, *exclude))


class HoldInterval:
    """s, the zero-order-hold interval of the coming control step, from the spacing of
    the calls: 0 until a second call (or, with ``start``, the time since ``start``),
    then the last positive spacing (a repeated time keeps it)."""

    def __init__(self, start: float | None = None) -> None:
        self._last = start
        self.hold = 0.0

    def update(self, t: float) -> float:
        """The hold from ``t`` (s), after a call at ``t``."""
        if self._last is not None and t > self._last:
            self.hold = t - self._last
        self._last = t
        return self.hold


def max_stable_step(controller: object) -> float:
    """s, the longest control period at which the planned, sampled law is stable.

    The law's own ``max_stable_step()`` (the smooth law, and what wraps it); laws without
    one (the open-loop profiles, the bang-bang switching law, the LQR) report no limit:
    ``math.inf``.
    """
    method = getattr(controller, "max_stable_step", None)
    return float(method()) if callable(method) else math.inf


class ErrorFeedback:
    """Shared plumbing of the rigid-body controllers: design values, planning, the error.

    Subclasses set ``name`` and implement ``_plan(e0, e_dot0)`` and
    ``_torque(tau, e, e_dot)`` (``tau = t - t0``, s), and extend :meth:`settings`.
    After :meth:`plan`, ``self.target_torque`` is ``a = I theta_ddot_target`` (N*m,
    eq 26).

    Args:
        inertia: kg*m^2, design total rigid inertia I about the slew axis.
        max_torque: N*m, design torque limit u0.
    """

    name: str = "error-feedback"
    needs_modal_state: bool = False  # hub-only sensing (Controller protocol)
    #: The law plans a rest-to-rest slew (its estimator starts from rest).
    rest_to_rest: bool = False

    def __init__(self, inertia: float, max_torque: float) -> None:
        self.inertia = checked_positive("inertia", inertia)
        self.max_torque = checked_positive("max_torque", max_torque)
        self._target: Target | None = None
        self._t0 = 0.0
        self.target_torque = 0.0
        self._inputs_xp = ops_of()  # the namespace of the planned inputs, set by plan
        #: The hub estimator the law plans from (None: it reads the sensors raw);
        #: :meth:`attach_estimator`.
        self.estimator: Any = None
        self.rest_rate_sigma = 0.0  # rad/s, a gyro sample's 1-sigma at rest (rest_rate)
        self._last_torque: Any = 0.0

    def attach_estimator(self, estimator: Any) -> None:
        """Plan from ``estimator`` (a :class:`~spaceslew.control.estimator.HubEstimator`):
        it is reset at :meth:`plan` (at rest for a rest-to-rest law), the start's error is
        its estimate, and it is updated at every call with the torque of the step before
        (what the loop records as ``estimated_angle`` and ``estimated_rate``)."""
        self.estimator = estimator
        sigma = np.asarray(estimator.channels.rest_rate_sigma, dtype=float)
        self.rest_rate_sigma = float(sigma.max()) if sigma.size == 1 else sigma

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        """Check the start and the target, then plan from the initial error (e0, e_dot0).

        Raises:
            ParameterError: a non-finite ``t0`` or measurement.
            UnreachableTargetError: ``|I theta_ddot_target| >= u0``.
        """
        self._t0 = checked_finite("t0", t0)
        self.target_torque = target_torque(self.inertia, target.acceleration, self.max_torque)
        self._target = target
        values = (measurement.angle, measurement.rate, target.angle, target.rate, t0)
        self._inputs_xp = ops_of(*values, target.acceleration, self.inertia)
        e0, e_dot0 = self.error(self._t0, measurement)
        if self.estimator is not None:
            self.estimator.reset(self._t0, measurement, at_rest=self.rest_to_rest)
            self._last_torque = 0.0
            e0 = self.error(self._t0, Measurement(*self.estimator.estimate))[0]
        self._plan(e0, e_dot0)

    def error(self, t: float, measurement: Measurement) -> tuple[float, float]:
        """(e rad, e_dot rad/s) at time ``t`` s, eqs (23)-(24)."""
        if self._target is None:
            raise SimulationError(f"controller {self.name!r} called before plan()")
        angle, rate, xp = measurement.angle, measurement.rate, self._inputs_xp
        if not xp.all(xp.isfinite(angle) & xp.isfinite(rate) & xp.isfinite(t)):
            raise ParameterError(
                f"controller {self.name!r} needs a finite time and measurement, got "
                f"t = {t!r} s, angle = {angle!r} rad, rate = {rate!r} rad/s"
            )
        target_angle, target_rate, _ = self._target.state(t)
        return angle - target_angle, rate - target_rate

    def __call__(self, t: float, measurement: Measurement) -> float:
        e, e_dot = self.error(t, measurement)
        if self.estimator is None:
            return self._torque(t - self._t0, e, e_dot)
        self.estimator.update(t, measurement, self._last_torque)
        self._last_torque = self._torque(t - self._t0, e, e_dot)
        return self._last_torque

    def settings(self) -> dict[str, float | str | bool]:
        return {"law": self.name, "inertia": self.inertia, "max_torque": self.max_torque}

    def _plan(self, e0: float, e_dot0: float) -> None:
        raise NotImplementedError

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        raise NotImplementedError


def rest_rate(name: str, e_dot0: float, rate_sigma: float = 0.0) -> float:
    """The initial error rate a rest-to-rest law ``name`` plans with: 0 (rest), or
    NotAtRestError when the measured ``e_dot0`` (rad/s) is inconsistent with a start at
    rest within :data:`REST_RATE_TOL`.

    The spacecraft is taken at rest (the prior); a gyro sample of 1-sigma ``rate_sigma``
    (rad/s: its white noise and unknown bias, :attr:`spaceslew.control.estimator.Channels.
    rest_rate_sigma`; 0 for ideal sensors) refutes that only beyond ``REST_RATE_TOL +
    REST_FALSE_ALARM_SIGMAS rate_sigma``: a spacecraft whose rate is within the tolerance
    is refused with probability at most :data:`REST_FALSE_ALARM`. The true start of a run
    is checked exactly before the run (:func:`spaceslew.sim.simulate.check_rest_start`)."""
    bound = REST_RATE_TOL + REST_FALSE_ALARM_SIGMAS * rate_sigma
    if abs(e_dot0) > bound:
        raise NotAtRestError(
            f"{name} is a rest-to-rest law: the measured initial error rate must be 0 rad/s "
            f"(within {bound:.3g} rad/s: the settling tolerance {REST_RATE_TOL:.3g} rad/s "
            f"plus {REST_FALSE_ALARM_SIGMAS:.2f} x the gyro's {rate_sigma:.3g} rad/s "
            f"1-sigma), got {e_dot0!r} rad/s (fly a law that is not rest-to-rest)"
        )
    return 0.0


def rest_to_rest_plans(
    name: str, e0: Any, e_dot0: Any, rate_sigma: Any, design: Callable[[float], Any]
) -> tuple[list[Any], dict[int, str]]:
    """Each run's plan of a batch of rest-to-rest law ``name``: ``design(e0)`` once per
    distinct initial error (rad; None for 0), and the runs refused by :func:`rest_rate`
    (index -> why; their plan is None), from the ``(nsim,)`` errors, rates (rad/s) and
    gyro 1-sigmas (rad/s)."""
    runs = np.broadcast_arrays(np.atleast_1d(e0), e_dot0, rate_sigma)
    plans: list[Any] = []
    failures: dict[int, str] = {}
    designed: dict[float, Any] = {}
    for i, (e, rate, sigma) in enumerate(zip(*(r.tolist() for r in runs), strict=True)):
        try:
            rest_rate(name, rate, sigma)
        except NotAtRestError as refusal:
            failures[i] = str(refusal)
            plans.append(None)
            continue
        if e not in designed:
            designed[e] = None if e == 0.0 else design(e)
        plans.append(designed[e])
    return plans, failures


def fixed_target(name: str, target: Target) -> Target:
    """``target`` if it is fixed, else the ParameterError of a rest-to-rest law ``name``."""
    if target.kind != "fixed":
        raise ParameterError(
            f"{name} is a rest-to-rest law: the target must be fixed, got a {target.kind} "
            f"target (rate {target.rate!r} rad/s, acceleration {target.acceleration!r} rad/s^2)"
        )
    return target
