"""Every rule of the single-run path, checked over a campaign's dispersed ranges before
any run: :func:`check_runs`.

A run's spacecraft, hardware and scenario are built only when its chunk runs, so a
value a run cannot fly would stop the campaign there (and on every restart). Instead
each rule is checked at every corner of the dispersed ranges: the parameters are cut
into groups such that every rule's parameters lie within one group (:data:`GROUPS`:
the spacecraft and the initial state, which t_rigid, the target and the MuJoCo cost tie
together; the torque path with max_torque; the wheel's speeds; the sensors; each other
hardware key alone; at most 10 parameters, 1024 corners, in a group), and every corner
of each group's ranges, the other parameters nominal, is built as a run and put through
the single-run refusals: the tables' own rules, the actuator's rules against the
spacecraft (deadband, torque quantum), the wheel's initial speed within its limit, the
sensors' sampling at the control period, the control period and the sensors' sample
period against the manoeuvre (t_rigid / 20), the target acceleration within I a < u0,
the rest-to-rest start, and, on MuJoCo, the cost bound.
Every rule is monotone in each parameter over a range, so its worst case is a corner.

The nominal run is checked first, then the corners. A normal distribution is
unbounded: its corners are taken at :data:`NORMAL_REACH_SIGMAS` sigmas, and a rule
broken there is reported as reachable. A zero initial error with no initial rate (no
manoeuvre) is refused wherever the initial error's range holds zero.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.params import Hardware
from spaceslew.params.hardware import check_hardware

__all__ = ["GROUPS", "MAX_GROUP_CORNERS", "check_runs", "part_changes"]

#: sigmas at which a normal's corner is taken (a draw beyond is possible, not plausible).
NORMAL_REACH_SIGMAS = 8.0
#: Most corners of one group (10 parameters: 7 spacecraft, 3 initial-state), ~1 ms each.
MAX_GROUP_CORNERS = 1024
_TORQUE_PATH = ("actuator.deadband", "actuator.torque_quantum")
_WHEEL = ("actuator.initial_wheel_speed", "actuator.max_wheel_speed")
_FRICTION = ("actuator.viscous_friction", "actuator.wheel_inertia")
#: The groups, each a predicate on the parameter name; a parameter may be in several
#: (max_torque is in the first two): every rule's parameters lie within one group.
GROUPS = (
    ("the spacecraft and the initial state", lambda p: "." not in p),
    ("the torque path and max_torque", lambda p: p in _TORQUE_PATH or p == "max_torque"),
    ("the wheel's speeds", lambda p: p in _WHEEL),
    ("the wheel's friction", lambda p: p in _FRICTION or p == "hub_inertia"),
    ("the sensors", lambda p: p.startswith("sensors.")),
)  # fmt: skip


def part_changes(table: str, values: dict[str, float]) -> dict[str, Any]:
    """The keys of hardware ``table`` among dispersed ``values`` (``"table.key"``
    -> value), as that table's field values (a damping ratio is a one-mode list)."""
    prefix = f"{table}."
    changes: dict[str, Any] = {
        k[len(prefix) :]: v for k, v in values.items() if k.startswith(prefix)
    }
    if "damping_ratio" in changes:
        changes["damping_ratio"] = (changes["damping_ratio"],)
    return changes


def _groups(parameters: tuple[str, ...]) -> list[tuple[str, list[str]]]:
    groups = [(label, [p for p in parameters if member(p)]) for label, member in GROUPS]
    grouped = {p for _, found in groups for p in found}
    return [g for g in groups if g[1]] + [(p, [p]) for p in parameters if p not in grouped]


def _reach(dispersion: Any, nominal: float) -> list[float]:
    low, high = dispersion.bounds(nominal)
    sigmas = NORMAL_REACH_SIGMAS * dispersion.spread
    low = low if math.isfinite(low) else nominal - sigmas
    high = high if math.isfinite(high) else nominal + sigmas
    return sorted({low, high})


def check_runs(spec: Any, duration: float | None = None) -> None:
    """Refuse ``spec`` (a CampaignSpec) if a corner of its dispersed ranges breaks a rule
    of the single-run path (module docstring), naming the dispersed keys, their values
    there and the rule."""
    _check_zero_angle(spec)
    try:
        check_run(spec, {}, duration)
    except ParameterError as exc:
        raise ParameterError(f"the nominal run: {exc}") from None
    by_name = {d.parameter: d for d in spec.dispersions}
    for label, names in _groups(spec.parameters):
        if 2 ** len(names) > MAX_GROUP_CORNERS:
            raise ParameterError(
                f"[dispersions] disperses {len(names)} parameters of {label} ({names}); "
                f"at most {int(math.log2(MAX_GROUP_CORNERS))} can be checked corner by corner"
            )
        ranges = [_reach(by_name[n], spec.nominal(n)) for n in names]
        for corner in itertools.product(*ranges):
            values = dict(zip(names, corner, strict=True))
            try:
                check_run(spec, values, duration)
            except ParameterError as exc:
                shown = ", ".join(f"{k} = {v:.6g}" for k, v in values.items())
                raise ParameterError(f"[dispersions] can reach {shown}: {exc}") from None


def check_run(spec: Any, values: dict[str, float], duration: float | None) -> None:
    """The single-run refusals of the run whose dispersed values are ``values``."""
    from spaceslew.params import wheel_spin_inertia
    from spaceslew.sim.actuator import check_friction
    from spaceslew.sim.sensors import sample_period
    from spaceslew.sim.simulate import check_before_build

    craft = spec.spacecraft_of(values)
    parts = {}
    for table in Hardware.TABLES:
        changes = part_changes(table, values)
        nominal = getattr(spec.hardware, table)
        parts[table] = replace(nominal, **changes) if changes else nominal
    hardware = check_hardware(craft, Hardware(**parts))
    sample_period(hardware.sensors, spec.control_dt)
    wheel = wheel_spin_inertia(craft, hardware.actuator)
    check_friction(hardware.actuator, spec.control_dt, wheel)
    state = {k: values[k] for k in spec.initial if k in values}
    law = spec.laws[0]
    scenario = spec.nominal_scenario(law, duration).with_(
        spacecraft=craft, hardware=hardware, **state
    )
    _check_target(scenario, craft)
    for law in spec.laws:
        check_before_build(scenario.with_(law=law, settings=spec.law_settings(law)))


def _check_target(scenario: Any, craft: Any) -> None:
    accel = scenario.target_acceleration
    for who, params in (("the run's", craft), ("the design's", scenario.design_params)):
        if not abs(accel) * params.total_inertia < params.max_torque:
            raise ParameterError(
                f"target acceleration {accel!r} rad/s^2 needs |I a| = "
                f"{abs(accel) * params.total_inertia!r} N*m >= {who} max_torque = "
                f"{params.max_torque!r} N*m"
            )


def _check_zero_angle(spec: Any) -> None:
    """A run with no manoeuvre (zero error, zero rate) is refused, as ``slew --angle 0``."""
    found = {d.parameter: d for d in spec.dispersions}
    if spec.initial["initial_error_rate"] != 0.0 or "initial_error_rate" in found:
        return
    nominal = spec.initial["initial_error"]
    low, high = (
        found["initial_error"].bounds(nominal) if "initial_error" in found else (nominal, nominal)
    )
    if low <= 0.0 <= high:
        where = (
            f"[dispersions.initial_error] ({found['initial_error'].kind}) reaches 0 rad"
            if "initial_error" in found
            else "[campaign] angle_deg (or initial_error_deg) is 0"
        )
        raise ParameterError(
            f"{where}: a run with a zero initial error and rate has no manoeuvre (as "
            "slew --angle 0); give a non-zero angle whose range stays clear of 0"
        )
