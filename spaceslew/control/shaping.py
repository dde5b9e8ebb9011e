"""Two shaped controllers: the rigid bang-bang convolved with an input shaper, and any law's
command passed through one (the shapers: :mod:`spaceslew.control.shapers`).

Controllers
-----------
* :class:`ShapedBangBang` (name = the shaper's kind): OPEN LOOP. ``plan`` computes the
  rigid-body time-optimal bang-bang profile from the planned initial error (eq 9 and
  its two arcs, :func:`spaceslew.control.rigid.arc_times`; rest-to-rest: ``-u0 sgn(e0)``
  until ``t_rigid / 2``, then ``+u0 sgn(e0)`` until ``t_rigid``) and convolves it with the
  shaper. Measurements are ignored after ``plan``.
* :class:`ShapedCommand`: wraps any closed-loop controller and outputs
  ``sum_i A_i u(t - t_i)`` from a history of the wrapped controller's commands.

Sampling. A closed loop holds each command over a control period ``h``. Sampling a
profile with jumps at the instants ``t_k`` would move every jump by up to ``h`` and spoil
the cancellation by ``O(omega h)``. Both controllers therefore output the MEAN of the
shaped continuous-time command over the coming hold interval ``[t, t + h]``, with ``h``
taken from the spacing of the last two calls (the first call outputs the value at
``t``). The held torque then carries each interval's exact impulse and the residual
error is ``O((omega h)^2)``.

Batches (:mod:`spaceslew.control.base`): the planned profile's switch and final times
may differ per run, the wrapped command may be an ``(nsim,)`` array; the clock (``t``)
and the shaper are shared by the whole batch.
"""

from __future__ import annotations

import bisect

import numpy as np

from spaceslew.control.arrays import ops_of
from spaceslew.control.base import (
    ErrorFeedback,
    HoldInterval,
    Measurement,
    Target,
    max_stable_step,
)
from spaceslew.control.rigid import arc_times
from spaceslew.control.shapers import Shaper
from spaceslew.control.tracking import arc_torques
from spaceslew.errors import ParameterError, SimulationError

#: ShapedCommand drops the command history older than the shaper's window every this
#: many calls (memory bounded by the window, not the run length).
_FORGET_EVERY = 1000


class _PiecewiseConstant:
    """A right-continuous step signal: ``values[j]`` on ``[breaks[j], breaks[j+1])``.

    Zero before the first break; the last value holds for ever. Appendable, with a running
    integral so that means over intervals cost one bisection each.
    """

    def __init__(self) -> None:
        self._breaks: list[float] = []
        self._values: list[float] = []
        self._integral: list[float] = []  # of the signal from breaks[0] to breaks[j]

    def append(self, time: float, value: float) -> None:
        """Set the signal to ``value`` from ``time`` on (``time`` >= the last break)."""
        if self._breaks and time < self._breaks[-1]:
            raise SimulationError(
                f"signal times must not decrease: {time!r} s after {self._breaks[-1]!r} s"
            )
        if self._breaks and time == self._breaks[-1]:
            self._values[-1] = value
            return
        previous = (
            self._integral[-1] + self._values[-1] * (time - self._breaks[-1])
            if (self._breaks)
            else 0.0
        )
        self._breaks.append(time)
        self._values.append(value)
        self._integral.append(previous)

    def forget_before(self, time: float) -> None:
        """Drop the breaks no query at or after ``time`` s needs (bounded memory in long
        runs; the running integral keeps its origin, so later means are unchanged)."""
        j = bisect.bisect_right(self._breaks, time) - 1
        if j > 0:
            del self._breaks[:j], self._values[:j], self._integral[:j]

    def _antiderivative(self, time: float) -> float:
        j = bisect.bisect_right(self._breaks, time) - 1
        if j < 0:
            return 0.0
        return self._integral[j] + self._values[j] * (time - self._breaks[j])

    def value(self, time: float) -> float:
        j = bisect.bisect_right(self._breaks, time) - 1
        return self._values[j] if j >= 0 else 0.0

    def mean(self, start: float, length: float) -> float:
        """Mean over ``[start, start + length]`` (the value at ``start`` if ``length`` is 0)."""
        if length <= 0.0:
            return self.value(start)
        return (self._antiderivative(start + length) - self._antiderivative(start)) / length


class _Profile:
    """The time-optimal profile ``u1 + a`` on ``[0, t1)``, ``u2 + a`` on ``[t1, t_f)``,
    ``a`` after (zero before 0), as :class:`_PiecewiseConstant`'s ``value`` and ``mean``,
    in closed form so that ``t1``, ``t_f`` and the torques may be per-run arrays. Each
    mean is the same sum of the same products as the list form, hence bit-identical."""

    def __init__(self, t1: float, t_f: float, values: tuple[float, float, float]) -> None:
        self.t1, self.t_f, self.values = t1, t_f, values
        self._xp = ops_of(t1, t_f, *values)

    def _antiderivative(self, time: float) -> float:
        xp, (v0, v1, v2) = self._xp, self.values
        first = xp.minimum(xp.maximum(time, 0.0), self.t1)
        second = xp.minimum(xp.maximum(time - self.t1, 0.0), self.t_f - self.t1)
        return v0 * first + v1 * second + v2 * xp.maximum(time - self.t_f, 0.0)

    def value(self, time: float) -> float:
        xp, (v0, v1, v2) = self._xp, self.values
        later = xp.where(time < self.t_f, v1, v2)
        return xp.where(time < 0.0, 0.0, xp.where(time < self.t1, v0, later))

    def mean(self, start: float, length: float) -> float:
        """Mean over ``[start, start + length]`` (the value at ``start`` if ``length`` is 0)."""
        if length <= 0.0:
            return self.value(start)
        return (self._antiderivative(start + length) - self._antiderivative(start)) / length


def _shaped_mean(
    signal: _PiecewiseConstant | _Profile, shaper: Shaper, t: float, hold: float
) -> float:
    """``sum_i A_i`` times the mean of ``signal(. - t_i)`` over ``[t, t + hold]``."""
    return sum(
        a * signal.mean(t - ti, hold)
        for ti, a in zip(shaper.times, shaper.amplitudes, strict=True)
    )


class ShapedBangBang(ErrorFeedback):
    """Open-loop rigid-body bang-bang profile convolved with an input shaper.

    ``plan`` builds the time-optimal profile of the planned error (module docstring): on
    the error ``I e_ddot = u - a`` (``a = I theta_ddot_target``, eq 26) the torques on the
    two arcs are ``u1 + a``, ``u2 + a`` (eq 39, so ``|u| = u0``), switching at ``t1`` and
    ending at ``t_f`` of eq (9), then ``a``. Every value is within ``[-u0, u0]`` and the
    shaper's amplitudes are positive with sum 1, so the shaped command is too. After
    ``plan`` the measurements are not used: this is the classical open-loop baseline.

    Args:
        inertia: kg*m^2, design total rigid inertia I.
        max_torque: N*m, u0.
        shaper: the impulse sequence (e.g. :func:`first_mode_shaper`).
    """

    def __init__(self, inertia: float, max_torque: float, shaper: Shaper) -> None:
        super().__init__(inertia, max_torque)
        if not isinstance(shaper, Shaper):
            raise ParameterError(f"shaper must be a Shaper, got {type(shaper).__name__}")
        self.shaper = shaper
        self.name = shaper.kind
        self._profile = _Profile(0.0, 0.0, (0.0, 0.0, 0.0))
        self._hold = HoldInterval()
        self.switch_time = 0.0  # s after t0, of the unshaped profile
        self.rigid_time = 0.0  # s, t_f of eq (9)

    def _plan(self, e0: float, e_dot0: float) -> None:
        a = self.target_torque
        sign, t1, t_f = arc_times(e0, e_dot0, self.inertia, self.max_torque, a)
        u1, u2 = arc_torques(sign, a, self.max_torque)
        self.switch_time, self.rigid_time = t1, t_f
        self._profile = _Profile(t1, t_f, (u1 + a, u2 + a, a))
        self._hold = HoldInterval()

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        """N*m, the shaped profile's mean over the coming hold (clipped to +-u0 against
        the round-off of the mean, a few 1e-14 relative)."""
        mean = _shaped_mean(self._profile, self.shaper, tau, self._hold.update(tau))
        xp, u0 = self._profile._xp, self.max_torque
        return xp.minimum(xp.maximum(mean, -u0), u0)

    @property
    def manoeuvre_time(self) -> float:
        """s, the end of the shaped profile: ``t_f`` of eq (9) plus the shaper's duration."""
        return self.rigid_time + self.shaper.duration

    def settings(self) -> dict[str, float | str | bool]:
        return super().settings() | self.shaper.settings()


class ShapedCommand:
    """Any closed-loop controller with its command passed through an input shaper.

    The output is ``sum_i A_i u(t - t_i)``, ``u`` the wrapped controller's command
    history (zero before ``plan``), averaged over the coming hold interval as the module
    docstring explains. The plant therefore receives the command with a spread of delays
    up to the shaper's duration (half a first-mode period for ZV, a full one for ZVD and
    EI): the wrapped controller's feedback acts on a plant it does not see delayed, so its
    phase margin shrinks and a law tuned without the shaper may overshoot or settle
    later. The torque limit still holds (positive amplitudes summing to 1).

    ``needs_modal_state`` is the wrapped controller's.
    """

    def __init__(self, controller: object, shaper: Shaper) -> None:
        if not callable(controller) or not hasattr(controller, "plan"):
            raise ParameterError(
                f"controller must have plan() and __call__, got {type(controller).__name__}"
            )
        if not isinstance(shaper, Shaper):
            raise ParameterError(f"shaper must be a Shaper, got {type(shaper).__name__}")
        self.inner = controller
        self.shaper = shaper
        self.name = f"{getattr(controller, 'name', 'controller')}+{shaper.kind}"
        self.needs_modal_state = controller.needs_modal_state
        self._history = _PiecewiseConstant()
        self._hold = HoldInterval()
        self._calls = 0

    def plan(self, t0: float, measurement: Measurement, target: Target) -> None:
        self.inner.plan(t0, measurement, target)  # type: ignore[attr-defined]
        self._history = _PiecewiseConstant()
        self._hold = HoldInterval()
        self._calls = 0

    def __call__(self, t: float, measurement: Measurement) -> float:
        command = self.inner(t, measurement)  # type: ignore[operator]
        if not isinstance(command, np.ndarray):
            command = float(command)
        self._history.append(t, command)
        hold = self._hold.update(t)
        self._calls += 1
        if self._calls % _FORGET_EVERY == 0:
            self._history.forget_before(t - self.shaper.duration - hold)
        return _shaped_mean(self._history, self.shaper, t, hold)

    def max_stable_step(self) -> float:
        """s, the wrapped law's limit (:func:`spaceslew.control.base.max_stable_step`);
        the shaper's delays only lower the true one."""
        return max_stable_step(self.inner)

    def settings(self) -> dict[str, float | str | bool]:
        inner = dict(self.inner.settings())  # type: ignore[attr-defined]
        return (
            inner | self.shaper.settings() | {"law": self.name, "inner_law": inner.get("law", "")}
        )
