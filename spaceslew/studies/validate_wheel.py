"""A case the flown wheel cannot hold: its momentum need against the wheel's capacity.

A reaction wheel turns the hub by storing the angular momentum the hub gains. The hub
and its appendages (inertia ``I``, ``spacecraft.total_inertia``) and the wheel (spin
inertia ``J_w``, speed ``psi_dot`` relative to the hub) keep ``I theta_dot + J_w
(theta_dot + psi_dot)`` constant (the motor's and the bearing's torques are internal).
To end a case tracking its target the hub must turn at the target's rate
``theta_dot_T(t_end)``, so the wheel must reach, relative to the hub,

.. math:: J_w \\dot\\psi_{end} = J_w \\dot\\psi_0
          - (I + J_w)\\,(\\dot\\theta_T(t_{end}) - \\dot\\theta_0),

whatever the law (a lower bound: a law's transient can need more). The wheel holds
``J_w W`` (``W`` = ``max_wheel_speed``). When ``|J_w psi_dot_end| > J_w W`` the case as
stated is physically unreachable: no law can settle on the target within it, on any
plant (:func:`wheel_limit`).

Then ``validate`` compares the plants where they fly the same manoeuvre, up to the first
sample at which either plant's wheel reaches ``W`` (:func:`saturation_index`, :func:`until`);
after it the target runs away from a hub that can turn no faster, and the plants' small
differences are those of a free coast thousands of degrees long. The case reports the
named outcome "beyond the wheel's momentum capacity" with both numbers, and counts the
plants' agreement on when the wheel saturates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from spaceslew.params import wheel_spin_inertia
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario

__all__ = ["WheelLimit", "saturation_index", "until", "wheel_limit"]


@dataclass(frozen=True)
class WheelLimit:
    """A case beyond its wheel's capacity (module docstring).

    Attributes:
        need: N*m*s, ``|J_w psi_dot_end|``, the wheel's momentum relative to the hub
            that tracking the target at the case's end needs.
        capacity: N*m*s, ``J_w W``.
        reachable_rate: rad/s, the hub's fastest rate with the wheel at its limit,
            ``theta_dot_0 + d J_w (W + d psi_dot_0) / (I + J_w)``, ``d`` the sign of the
            rate change the target needs.
        target_rate: rad/s, the target's rate at the case's end.
    """

    need: float
    capacity: float
    reachable_rate: float
    target_rate: float

    def describe(self) -> str:
        """One line with both numbers."""
        return (
            f"beyond the wheel's momentum capacity: tracking needs {self.need:.3g} N*m*s, "
            f"the wheel holds {self.capacity:.3g} N*m*s (hub rate at most "
            f"{self.reachable_rate:.3g} rad/s, target {self.target_rate:.3g} rad/s)"
        )


def wheel_limit(scenario: Scenario, duration: float) -> WheelLimit | None:
    """The :class:`WheelLimit` of ``scenario`` run for ``duration`` s, or None when its
    wheel is unlimited or holds what the case needs."""
    actuator = scenario.hardware.actuator
    if not actuator.max_wheel_speed:
        return None
    j_w = wheel_spin_inertia(scenario.spacecraft, actuator)
    inertia = scenario.spacecraft.total_inertia
    target_rate = scenario.target().state(duration)[1]
    start_rate = scenario.start().rate
    psi_0 = actuator.initial_wheel_speed
    need = abs(j_w * psi_0 - (inertia + j_w) * (target_rate - start_rate))
    capacity = j_w * actuator.max_wheel_speed
    if need <= capacity:
        return None
    direction = math.copysign(1.0, target_rate - start_rate)
    stored = j_w * (capacity / j_w + direction * psi_0)  # what the wheel can still take
    reachable = start_rate + direction * stored / (inertia + j_w)
    return WheelLimit(need, capacity, reachable, target_rate)


def saturation_index(result: SlewResult, max_wheel_speed: float) -> int | None:
    """The first sample at which the wheel's speed reaches ``max_wheel_speed`` (rad/s,
    relative to the hub), or None if it never does."""
    at_limit = np.flatnonzero(np.abs(result.series["wheel_speed"]) >= max_wheel_speed)
    return int(at_limit[0]) if at_limit.size else None


def until(result: SlewResult, last: int) -> SlewResult:
    """``result``'s samples ``0 .. last``, as a result of its own."""
    series = {name: values[: last + 1] for name, values in result.series.items()}
    return replace(result, series=series, coordinates=result.coordinates[: last + 1])
