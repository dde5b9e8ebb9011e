"""Rigid-body minimum time (eqs 9-10) and the bang-bang law (7)-(8), on an exact rigid body."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from rigid_plant import sign_changes, simulate

from spaceslew.control.base import Measurement, Target
from spaceslew.control.rigid import (
    BangBang,
    arc_times,
    minimum_time,
    rest_to_rest_time,
    switching_function,
)
from spaceslew.errors import ParameterError, SimulationError, UnreachableTargetError
from spaceslew.params import DEFAULT_SPACECRAFT

INERTIA = DEFAULT_SPACECRAFT.total_inertia  # kg*m^2, 30.6667
U0 = DEFAULT_SPACECRAFT.max_torque  # N*m, 5
DT = 1e-3  # s, the project's 1 kHz control step

angles = st.floats(-0.6, 0.6)  # rad
rates = st.floats(-0.3, 0.3)  # rad/s


def eq9(e0: float, e_dot0: float) -> float:
    """Eq (9) with the dots restored, written out independently of the library."""
    s0 = e0 + INERTIA * e_dot0 * abs(e_dot0) / (2 * U0)
    sign = 1.0 if s0 >= 0 else -1.0
    h = INERTIA * e_dot0 / U0
    return h * sign + 2 * math.sqrt(max(INERTIA / U0 * e0 * sign + 0.5 * h * h, 0.0))


@given(angles, rates)
def test_minimum_time_is_eq9_and_rest_to_rest_is_eq10(e0: float, e_dot0: float) -> None:
    assert minimum_time(e0, e_dot0, INERTIA, U0) == pytest.approx(eq9(e0, e_dot0), abs=1e-12)
    assert minimum_time(e0, 0.0, INERTIA, U0) == pytest.approx(
        rest_to_rest_time(e0, INERTIA, U0), rel=1e-12
    )


def test_rest_to_rest_time_of_the_15_deg_slew() -> None:
    """(10): t = 2 sqrt(I theta/u0); by symmetry the switch is at half time."""
    angle = math.radians(15.0)
    t_f = rest_to_rest_time(angle, INERTIA, U0)
    assert t_f == pytest.approx(2.0 * math.sqrt(INERTIA * angle / U0), rel=1e-15)
    _, t1, t_total = arc_times(-angle, 0.0, INERTIA, U0)
    assert (t1, t_total) == pytest.approx((t_f / 2.0, t_f), rel=1e-12)


def _reach_index(run, target_torque: float) -> int:
    """First sample at rest at the origin to the sampled law's own precision."""
    angle_tol = (U0 + abs(target_torque)) * DT**2 / (8.0 * INERTIA)
    rate_tol = 1e-9 * U0 * DT / INERTIA
    at_rest = (np.abs(run.error) <= angle_tol) & (np.abs(run.error_rate) <= rate_tol)
    assert at_rest.any(), "never reached the origin"
    return int(np.argmax(at_rest))


@settings(max_examples=25, deadline=None)
@given(angles, rates, st.floats(-0.1, 0.1), st.floats(-0.08, 0.08))
def test_sampled_bang_bang_reaches_origin_at_eq9_time_with_one_switch(
    e0: float, e_dot0: float, target_rate: float, target_accel: float
) -> None:
    a = INERTIA * target_accel
    sign, t1, t_f = arc_times(e0, e_dot0, INERTIA, U0, a)
    assume(t1 > 2 * DT and t_f - t1 > 2 * DT)  # both arcs span a sampled switch
    target = Target(angle=0.3, rate=target_rate, acceleration=target_accel)
    controller = BangBang(INERTIA, U0, control_dt=DT)
    run = simulate(controller, target, 0.3 + e0, target_rate + e_dot0, INERTIA, DT, t_f + 0.1)
    k = _reach_index(run, a)
    assert abs(run.t[k] - t_f) <= DT
    assert controller.planned_time == pytest.approx(t_f, rel=1e-12)
    assert sign_changes(run.torque - a, threshold=1e-9 * U0) == 1
    assert np.all(np.abs(run.torque) <= U0 * (1 + 1e-12))
    assert np.abs(run.torque[k:] - a).max() <= 1e-9 * U0  # holds the target, no chatter
    assert np.abs(run.error[k:]).max() <= (U0 + abs(a)) * DT**2 / (8.0 * INERTIA)


def test_pointwise_bang_bang_discrete_behaviour() -> None:
    """The law as printed, sampled: one late switch, a near miss of at most
    2 |e_dot_switch| dt at t_f + 2 dt, then chatter within u0 dt^2 / I of the origin,
    switching at least every other step."""
    e0 = -math.radians(15.0)
    t_f = rest_to_rest_time(e0, INERTIA, U0)
    rate_switch = U0 / INERTIA * t_f / 2.0
    run = simulate(BangBang(INERTIA, U0), Target(), e0, 0.0, INERTIA, DT, t_f + 1.0)
    early = run.t <= t_f + 2 * DT
    assert sign_changes(run.torque[early]) == 1
    near = (run.t >= t_f) & early
    assert np.abs(run.error[near]).min() <= 2 * rate_switch * DT + U0 * DT**2 / INERTIA
    assert np.abs(run.error_rate[near]).min() <= U0 * DT / INERTIA
    late = run.t >= t_f + 0.5
    assert np.abs(run.error[late]).max() <= U0 * DT**2 / INERTIA
    assert sign_changes(run.torque[late]) >= 0.45 * np.count_nonzero(late)  # chatter


def test_exact_branches_on_the_curve_and_at_the_origin() -> None:
    inertia, u0, a = 2.0, 5.0, 3.0  # kg*m^2, N*m, N*m: the curve point below is exact
    controller = BangBang(inertia, u0)
    controller.plan(0.0, Measurement(0.0, 0.0), Target(acceleration=a / inertia))
    assert controller(0.0, Measurement(0.0, 0.0)) == a
    rate = 0.5  # rad/s, on the curve of eq (36): e = -I e_dot^2 / (2 (u0 + a))
    on_curve = -inertia * rate**2 / (2 * (u0 + a))
    assert switching_function(on_curve, rate, inertia, u0, a) == 0.0
    assert controller(0.0, Measurement(on_curve, rate)) == -u0
    assert controller(0.0, Measurement(on_curve + 1e-9, rate)) == -u0
    assert controller(0.0, Measurement(on_curve - 1e-9, rate)) == u0
    other_branch = inertia * rate**2 / (2 * (u0 - a))  # e_dot < 0 arrives under u0 - a
    assert switching_function(other_branch, -rate, inertia, u0, a) == 0.0
    assert controller(0.0, Measurement(other_branch, -rate)) == u0


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"inertia": 0.0, "max_torque": U0}, "inertia"),
        ({"inertia": INERTIA, "max_torque": -1.0}, "max_torque"),
        ({"inertia": INERTIA, "max_torque": 0.0}, "max_torque"),
        ({"inertia": INERTIA, "max_torque": U0, "control_dt": 0.0}, "control_dt"),
    ],
)
def test_bad_design_values_are_refused(kwargs: dict, text: str) -> None:
    with pytest.raises(ParameterError, match=text):
        BangBang(**kwargs)


def test_bad_use_is_refused_with_the_values() -> None:
    controller = BangBang(INERTIA, U0)
    with pytest.raises(SimulationError, match="before plan"):
        controller(0.0, Measurement(0.0, 0.0))
    too_fast = U0 / INERTIA  # rad/s^2: needs exactly u0 to follow
    with pytest.raises(UnreachableTargetError, match=repr(too_fast)):
        controller.plan(0.0, Measurement(0.0, 0.0), Target(acceleration=too_fast))
    controller.plan(0.0, Measurement(0.1, 0.0), Target())
    with pytest.raises(ParameterError, match="nan"):
        controller(0.0, Measurement(math.nan, 0.0))
    with pytest.raises(ParameterError, match="inf"):
        controller(0.0, Measurement(0.0, math.inf))
    with pytest.raises(ParameterError, match="e_dot0"):
        minimum_time(0.1, math.nan, INERTIA, U0)


def test_settings_name_the_design() -> None:
    settings_ = BangBang(INERTIA, U0, control_dt=DT).settings()
    assert settings_ == {
        "law": "bang-bang",
        "inertia": INERTIA,
        "max_torque": U0,
        "sampled": True,
        "control_dt": DT,
    }


def test_control_package_is_pure_numpy() -> None:
    """No module of spaceslew.control imports MuJoCo (the laws see only hub data)."""
    code = (
        "import pkgutil, importlib, sys, spaceslew.control as c\n"
        "for m in pkgutil.iter_modules(c.__path__):\n"
        "    importlib.import_module(c.__name__ + '.' + m.name)\n"
        "print(sorted(n for n in sys.modules if n.split('.')[0] in ('mujoco', 'dm_control')))\n"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert output.stdout.strip() == "[]"
