"""The smooth law (11)-(22) on an exact rigid body: rise, switching line, bounds, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rigid_plant import manoeuvre_time, sign_changes, simulate

from spaceslew.control.base import Measurement, Target
from spaceslew.control.rigid import rest_to_rest_time
from spaceslew.control.smooth import (
    FIG3_SETTINGS,
    TANH_UNITS,
    SmoothSlew,
    rise_multiplier,
    rise_multiplier_rate,
    switching_line,
    tanh_sign,
)
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT

INERTIA = DEFAULT_SPACECRAFT.total_inertia  # kg*m^2
U0 = DEFAULT_SPACECRAFT.max_torque  # N*m
DT = 1e-3  # s
SLEW = -math.radians(15.0)  # rad, initial error of the paper's Figs 3-4

unit_interval = st.floats(0.0, 0.999)


@pytest.mark.parametrize("T1", [0.35, 1.0, 2.5])
def test_rise_multiplier_end_conditions_and_rate(T1: float) -> None:
    assert rise_multiplier(0.0, T1) == 0.0 and rise_multiplier_rate(0.0, T1) == 0.0
    assert rise_multiplier(T1, T1) == 1.0 and rise_multiplier_rate(T1, T1) == 0.0
    assert rise_multiplier(-1.0, T1) == 0.0 and rise_multiplier(3 * T1, T1) == 1.0
    h = 1e-6 * T1  # s, central difference step (truncation error ~ 2 h^2 / T1^3)
    times = np.linspace(h, T1 - h, 101)
    m = np.array([rise_multiplier(t, T1) for t in times])
    rate = [rise_multiplier_rate(t, T1) for t in times]
    central = [(rise_multiplier(t + h, T1) - rise_multiplier(t - h, T1)) / (2 * h) for t in times]
    np.testing.assert_allclose(central, rate, atol=1e-8 / T1)
    assert np.all(np.diff(m) > 0)
    assert rise_multiplier(0.0, 0.0) == 1.0  # no rise


def test_tanh_sign_tends_to_sgn() -> None:
    s = np.array([-0.3, -0.01, 0.01, 0.3])
    gaps = [
        np.abs([tanh_sign(x, alpha) for x in s] - np.sign(s)).max() for alpha in (0.9, 0.99, 0.999)
    ]
    assert gaps[0] > gaps[1] > gaps[2] and gaps[2] < 1e-4
    assert tanh_sign(0.0, 0.5) == 0.0


@given(st.floats(-1.0, 1.0), st.floats(0.01, 1.0), unit_interval, st.floats(0.0, 0.05))
def test_switching_line_shape(e_switch: float, rate: float, beta: float, phi: float) -> None:
    """(19)/(21): odd in e_dot, through the origin, curve s = 0 bounded by |e_switch|,
    and s = e + |e_switch| sgn(e_dot) far from e_dot = 0."""
    assert switching_line(0.0, 0.0, e_switch, beta, phi) == 0.0
    for e_dot in (rate, -rate):
        on_line = -switching_line(0.0, e_dot, e_switch, beta, phi)
        assert abs(on_line) < abs(e_switch) or on_line == -math.copysign(abs(e_switch), e_dot)
        assert switching_line(on_line, e_dot, e_switch, beta, phi) == pytest.approx(0.0, abs=1e-15)
    far = phi + 30.0 * (1.0 - beta)
    assert switching_line(0.1, far, e_switch, beta, phi) == pytest.approx(0.1 + abs(e_switch))
    assert switching_line(0.1, -far, e_switch, beta, phi) == pytest.approx(0.1 - abs(e_switch))


def _planned(**kwargs) -> SmoothSlew:
    controller = SmoothSlew(INERTIA, U0, **kwargs)
    controller.plan(0.0, Measurement(SLEW, 0.0), Target())
    return controller


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.0, 2.0),
    unit_interval,
    unit_interval,
    st.floats(0.0, 0.2),
    st.sampled_from(sorted(TANH_UNITS)),
    st.floats(-0.99, 0.99),
    st.booleans(),
    st.floats(0.0, 3.0),
    st.floats(-2.0, 2.0),
    st.floats(-2.0, 2.0),
)
def test_torque_never_exceeds_u0(
    T1, alpha, beta, phi, unit, accel_fraction, feedforward, t, e, e_dot
):
    """|u| <= u0 for any state, setting and reachable target (law (44), and (20)): the
    law itself, before the output clamp that only removes a rounding ulp."""
    controller = SmoothSlew(INERTIA, U0, T1, alpha, beta, phi, unit, feedforward)
    target = Target(acceleration=accel_fraction * U0 / INERTIA)
    controller.plan(0.0, Measurement(SLEW, 0.0), target)
    angle, rate, _ = target.state(t)
    e, e_dot = controller.error(t, Measurement(angle + e, rate + e_dot))
    assert abs(controller.law_torque(t, e, e_dot)) <= U0 * (1.0 + 1e-14)


@settings(max_examples=30, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(0.0, 1.0))
def test_controller_is_eqs_12_20_21(e: float, e_dot: float, t: float) -> None:
    """The per-step fast path equals the public functions composed (tanh unit deg)."""
    controller = _planned(T1=0.5, alpha=0.9, beta=0.8, phi=0.3, tanh_unit="deg")
    k = TANH_UNITS["deg"]
    s = switching_line(k * e, k * e_dot, k * controller.line_angle, 0.8, 0.3)
    expected = -U0 * tanh_sign(s, 0.9) * rise_multiplier(t, 0.5)
    assert controller(t, Measurement(e, e_dot)) == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_deg_unit_is_the_rad_law_with_rescaled_widths() -> None:
    """tanh_unit="deg" with (alpha, beta, phi) is the rad law with 1 - alpha and 1 - beta
    divided by k = 180/pi and phi in rad/s: the unit is a scale of the smoothing widths."""
    k = TANH_UNITS["deg"]
    deg = _planned(T1=0.35, alpha=0.93, beta=0.97, phi=0.5, tanh_unit="deg")
    rad = _planned(T1=0.35, alpha=1 - 0.07 / k, beta=1 - 0.03 / k, phi=0.5 / k)
    for t, e, e_dot in [(0.1, -0.2, 0.01), (1.0, -0.13, 0.2), (2.4, 0.001, 0.0005)]:
        measurement = Measurement(e, e_dot)
        assert deg(t, measurement) == pytest.approx(rad(t, measurement), rel=1e-9)


def test_rest_to_rest_switches_at_the_rise_corrected_half_angle() -> None:
    """(22) with (33): e_switch = e_hat0/2, e_hat0 = e0 + u0 T1^2/(40 I) for e_dot0 = 0."""
    T1 = 1.0
    controller = _planned(T1=T1, alpha=0.93, beta=0.97, tanh_unit="deg")
    assert controller.switch_angle == pytest.approx((SLEW + U0 * T1**2 / (40 * INERTIA)) / 2)
    run = simulate(controller, Target(), SLEW, 0.0, INERTIA, DT, 3.0)
    first = np.flatnonzero(np.diff(np.sign(run.torque[1:])))[0] + 1
    assert abs(run.error[first] - controller.switch_angle) <= abs(run.error_rate[first]) * DT


def test_manoeuvre_time_tends_to_the_minimum_time() -> None:
    """alpha, beta -> 1 and T1 -> 0: the manoeuvre time decreases to t_min of (10)."""
    t_min = rest_to_rest_time(SLEW, INERTIA, U0)
    times = []
    for width, T1 in [(0.1, 0.5), (0.03, 0.3), (0.01, 0.1), (0.003, 0.03), (0.001, 0.01)]:
        controller = SmoothSlew(INERTIA, U0, T1=T1, alpha=1 - width, beta=1 - width)
        run = simulate(controller, Target(), SLEW, 0.0, INERTIA, DT, 10.0)
        assert np.abs(run.torque).max() <= U0
        times.append(manoeuvre_time(run))
    gaps = np.array(times) - t_min
    assert np.all(np.diff(gaps) < 0), times
    assert abs(gaps[-1]) < 1e-3 * t_min, times


def test_max_stable_step_separates_smooth_sliding_from_chatter() -> None:
    """The sampled law's linearised stability limit holds on the nonlinear loop."""
    controller = _planned(**FIG3_SETTINGS, tanh_unit="deg")
    limit = controller.max_stable_step()  # s, 6e-5 s: the deg reading at 1 kHz chatters
    t_end = 1.3 * rest_to_rest_time(SLEW, INERTIA, U0)
    for factor, chatters in ((0.8, False), (1.25, True)):
        run = simulate(controller, Target(), SLEW, 0.0, INERTIA, factor * limit, t_end)
        tail = run.torque[run.t > t_end - 0.2]
        assert (sign_changes(tail, threshold=1e-3 * U0) > 100) == chatters


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"alpha": 1.0}, "alpha.*1.0"),
        ({"alpha": -0.1}, "alpha.*-0.1"),
        ({"beta": 1.0}, "beta.*1.0"),
        ({"beta": 1.5}, "beta.*1.5"),
        ({"T1": -0.2}, "T1.*-0.2"),
        ({"phi": -1.0}, "phi.*-1.0"),
        ({"tanh_unit": "grad"}, "grad"),
        ({"feedforward": "yes"}, "yes"),
        ({"max_torque": 0.0}, "max_torque.*0.0"),
        ({"max_torque": -5.0}, "max_torque.*-5.0"),
        ({"inertia": math.nan}, "inertia.*nan"),
    ],
)
def test_bad_settings_are_refused_with_the_value(kwargs: dict, text: str) -> None:
    args = {"inertia": INERTIA, "max_torque": U0} | kwargs
    with pytest.raises(ParameterError, match=text):
        SmoothSlew(**args)


def test_settings_record_every_design_value() -> None:
    assert SmoothSlew(INERTIA, U0, tanh_unit="deg").settings() == {
        "law": "smooth",
        "inertia": INERTIA,
        "max_torque": U0,
        **FIG3_SETTINGS,
        "tanh_unit": "deg",
        "feedforward": True,
    }
