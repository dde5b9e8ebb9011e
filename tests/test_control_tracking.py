"""Targets, motion-to-rest (eqs 23-33) and the accelerating target (34-48) on a rigid body."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rigid_plant import ANGLE_TOL, manoeuvre_time, simulate, zoh_step
from scipy.integrate import solve_ivp

from spaceslew.control.base import Measurement, Target
from spaceslew.control.rigid import minimum_time
from spaceslew.control.smooth import FIG3_SETTINGS, TANH_UNITS, SmoothSlew, rise_multiplier
from spaceslew.control.tracking import (
    arc_torques,
    equivalent_rest_angle,
    parabolic_sign,
    rise_corrected_rest_angle,
    rise_end_state,
    steady_state_error,
    switch_point,
    tanh_switch_offset,
)
from spaceslew.errors import ParameterError, UnreachableTargetError
from spaceslew.params import DEFAULT_SPACECRAFT

INERTIA = DEFAULT_SPACECRAFT.total_inertia  # kg*m^2
U0 = DEFAULT_SPACECRAFT.max_torque  # N*m
DT = 1e-3  # s
DEG = math.radians(1.0)  # rad per degree
# The paper's Fig 6: e0 = -57.3 deg, e_dot0 = 2 deg/s, target acceleration 5 deg/s^2.
FIG6_E0, FIG6_RATE0, FIG6_ACCEL = -57.3 * DEG, 2.0 * DEG, 5.0 * DEG
FIG6_TARGET_TORQUE = INERTIA * FIG6_ACCEL  # N*m, a = 2.68


def test_target_kinematics() -> None:
    target = Target.constant_acceleration(0.2, -0.1, 0.05)
    times = np.linspace(0.0, 10.0, 11)
    angle, rate, accel = np.array([target.state(t) for t in times]).T
    np.testing.assert_allclose(angle, 0.2 - 0.1 * times + 0.025 * times**2, rtol=1e-14)
    np.testing.assert_allclose(rate, -0.1 + 0.05 * times, rtol=1e-14, atol=1e-16)
    assert np.all(accel == 0.05)
    assert [t.kind for t in (Target.fixed(0.3), Target.constant_rate(0, 0.1), target)] == [
        "fixed",
        "constant_rate",
        "constant_acceleration",
    ]
    with pytest.raises(ParameterError, match="target rate.*nan"):
        Target(rate=math.nan)


@given(st.floats(-1, 1), st.floats(-0.5, 0.5), st.sampled_from([-3.0, -1.0, 2.0, 4.5]))
def test_equivalent_rest_angle_is_constant_on_a_saturated_arc(e0, e_dot0, u) -> None:
    """(27)-(28): e - I e_dot^2 / (2u) is conserved under constant I e_ddot = u."""
    e_hat = equivalent_rest_angle(e0, e_dot0, u, INERTIA)
    e, e_dot = zoh_step(e0, e_dot0, u, INERTIA, 0.7)
    assert equivalent_rest_angle(e, e_dot, u, INERTIA) == pytest.approx(e_hat, abs=1e-12)
    stop = -INERTIA * e_dot0 / u  # s, time at which e_dot = 0 on this arc
    assert zoh_step(e0, e_dot0, u, INERTIA, stop)[0] == pytest.approx(e_hat, abs=1e-12)


def _integrate_rise(e0, e_dot0, u, T1, target=0.0) -> tuple[float, float]:
    """(e, e_dot) at T1 of I e_ddot = u m(t) - a, by an adaptive integrator."""

    def rhs(t, y):
        return [y[1], (u * rise_multiplier(t, T1) - target) / INERTIA]

    solution = solve_ivp(rhs, (0.0, T1), [e0, e_dot0], rtol=1e-12, atol=1e-14)
    return float(solution.y[0, -1]), float(solution.y[1, -1])


@pytest.mark.parametrize(
    ("e0", "e_dot0", "u", "T1", "target"),
    [(-0.26, 0.0, 5.0, 0.35, 0.0), (0.4, -0.05, -5.0, 1.0, 0.0), (-1.0, 0.035, 5.0, 0.35, 2.68)],
)
def test_rise_formulas_agree_with_integration(e0, e_dot0, u, T1, target) -> None:
    """(31)-(32) (with the target torque acting unramped) and (33)/(37)."""
    simulated = _integrate_rise(e0, e_dot0, u, T1, target)
    np.testing.assert_allclose(
        rise_end_state(e0, e_dot0, u, INERTIA, T1, target), simulated, atol=1e-12
    )
    e_hat = equivalent_rest_angle(*simulated, u - target, INERTIA)
    assert rise_corrected_rest_angle(e0, e_dot0, u, INERTIA, T1, target) == pytest.approx(
        e_hat, abs=1e-12
    )
    if target == 0.0:  # printed (31)-(33)
        assert simulated == pytest.approx(
            (e0 + e_dot0 * T1 + 3 * u * T1**2 / (20 * INERTIA), e_dot0 + u * T1 / (2 * INERTIA)),
            abs=1e-12,
        )
        printed = e0 - INERTIA * e_dot0**2 / (2 * u) + T1 * e_dot0 / 2 + u * T1**2 / (40 * INERTIA)
        assert e_hat == pytest.approx(printed, abs=1e-12)


def test_printed_eq37_misses_the_integrated_rest_angle() -> None:
    """(37) ramps the target torque with m(t); the target does not wait (Fig 6 case)."""
    a, T1 = FIG6_TARGET_TORQUE, FIG3_SETTINGS["T1"]
    sign = parabolic_sign(FIG6_E0, FIG6_RATE0, a, INERTIA, U0)
    assert sign == -1.0
    driving = U0 * sign + a  # the printed bracket [u0 sgn(s_p0) + I theta_ddot_target]
    printed = (
        FIG6_E0
        + T1 * FIG6_RATE0 / 2
        + INERTIA * FIG6_RATE0**2 / (2 * driving)
        - driving * T1**2 / (40 * INERTIA)
    )
    simulated = equivalent_rest_angle(
        *_integrate_rise(FIG6_E0, FIG6_RATE0, -U0 * sign, T1, a), -U0 * sign - a, INERTIA
    )
    assert abs(printed - simulated) > 1e-3  # rad: the departure is real (0.06 deg)
    derived = rise_corrected_rest_angle(FIG6_E0, FIG6_RATE0, -U0 * sign, INERTIA, T1, a)
    assert derived == pytest.approx(simulated, abs=1e-12)


@given(st.floats(-1, 1), st.floats(-0.9, 0.9))
def test_switch_point_joins_the_two_arcs(e_hat0: float, fraction: float) -> None:
    """(40)-(43): the switch point is on the u1 arc from (e_hat0, 0) and the u2 arc into 0."""
    a = fraction * U0
    sign = 1.0 if e_hat0 >= 0 else -1.0
    u1, u2 = arc_torques(sign, a, U0)
    e_switch, rate = switch_point(e_hat0, sign, a, INERTIA, U0)
    assert e_switch == pytest.approx(e_hat0 + INERTIA * rate**2 / (2 * u1), abs=1e-12)
    assert e_switch == pytest.approx(INERTIA * rate**2 / (2 * u2), abs=1e-12)
    assert rate * e_hat0 <= 0.0  # moving towards the origin
    assert e_switch == pytest.approx(e_hat0 / 2 * (U0 + a * sign) / U0, abs=1e-12)  # (43)
    if a == 0.0:
        assert e_switch == e_hat0 / 2  # (29)


@pytest.mark.parametrize("unit", sorted(TANH_UNITS))
@pytest.mark.parametrize("a", [-3.0, -0.5, 2.68, 4.9])
def test_tanh_offset_and_steady_error_solve_eqs_45_and_48(a: float, unit: str) -> None:
    alpha, k = 0.93, TANH_UNITS[unit]
    s = tanh_switch_offset(alpha, a, U0, k)  # rad
    assert (U0 + a * math.copysign(1.0, s)) * math.tanh(k * s / (1 - alpha)) == pytest.approx(a)
    e_inf = steady_state_error(alpha, a, U0, k)  # rad
    assert -U0 * math.tanh(k * e_inf / (1 - alpha)) == pytest.approx(a)


def _first_sign_change(torque: np.ndarray) -> int:
    """Index of the first torque sample whose sign differs from the rise's."""
    return int(np.flatnonzero(np.diff(np.sign(torque[1:])))[0] + 1)


@pytest.mark.parametrize(
    ("e0_deg", "rate0_deg", "target"),
    [
        (-15.0, 2.0, Target()),
        (-15.0, -2.0, Target()),
        (30.0, 5.0, Target()),
        (10.0, -4.0, Target()),
        (-15.0, -2.0, Target.constant_rate(0.3, 2.0 * DEG)),  # a target moving away
    ],
)
def test_motion_to_rest_switches_where_eqs_29_and_33_predict(e0_deg, rate0_deg, target) -> None:
    """The control changes sign at e_hat0/2 of (33) (to one step's motion), and the
    trajectory then arrives at the origin; (28) without the rise would miss it."""
    e0, e_dot0, T1 = e0_deg * DEG, rate0_deg * DEG, 1.0
    controller = SmoothSlew(INERTIA, U0, T1=T1, alpha=0.93, beta=0.97, tanh_unit="deg")
    angle0, rate0, _ = target.state(0.0)
    run = simulate(controller, target, angle0 + e0, rate0 + e_dot0, INERTIA, DT, 6.0)
    sign = parabolic_sign(e0, e_dot0, 0.0, INERTIA, U0)
    predicted = rise_corrected_rest_angle(e0, e_dot0, -U0 * sign, INERTIA, T1) / 2
    assert controller.switch_angle == pytest.approx(predicted, abs=1e-15)
    k = _first_sign_change(run.torque)
    assert abs(run.error[k] - predicted) <= abs(run.error_rate[k]) * DT
    arrival = k + int(np.argmax(np.sign(run.error_rate[k:]) != np.sign(run.error_rate[k])))
    assert abs(run.error[arrival]) < ANGLE_TOL
    uncorrected = equivalent_rest_angle(e0, e_dot0, -U0 * sign, INERTIA) / 2
    assert abs(uncorrected - predicted) > 3 * ANGLE_TOL


def test_accelerating_target_is_intercepted_and_tracked() -> None:
    """Fig 6 case with law (44): the sign change sits at (43) thanks to (46)-(47), the body
    intercepts, and the torque settles at I theta_ddot_target as the error slides to 0."""
    target = Target(acceleration=FIG6_ACCEL)
    a = FIG6_TARGET_TORQUE
    controller = SmoothSlew(INERTIA, U0, **FIG3_SETTINGS)
    run = simulate(controller, target, FIG6_E0, FIG6_RATE0, INERTIA, DT, 40.0)
    assert np.abs(run.torque).max() <= U0
    k = _first_sign_change(run.torque)
    one_step = abs(run.error_rate[k]) * DT
    assert abs(run.error[k] - controller.switch_angle) <= one_step
    printed_47_shift = abs(controller.switch_offset * a / U0)  # rad, printed factor's shift
    assert printed_47_shift > 10 * one_step
    t_min = minimum_time(FIG6_E0, FIG6_RATE0, INERTIA, U0, a)
    t_track = manoeuvre_time(run)
    assert t_track is not None and t_min < t_track < 1.5 * t_min
    tail = run.t > 35.0
    assert np.abs(run.torque[tail] - a).max() < 1e-4 * U0
    assert np.abs(run.error[tail]).max() < 0.05 * ANGLE_TOL  # still sliding in, slowly:
    assert np.all(np.diff(np.abs(run.error[tail])) < 0)  # tau = |e_switch|/(1-beta) = 9 s


@pytest.mark.parametrize(
    ("unit", "settings_", "dt", "duration"),
    [
        ("rad", FIG3_SETTINGS, 5e-3, 90.0),
        ("deg", {"T1": 0.35, "alpha": 0.5, "beta": 0.5, "phi": 1.0}, DT, 25.0),
    ],
)
def test_law_20_tracks_an_accelerating_target_with_the_steady_error_of_eq48(
    unit, settings_, dt, duration
) -> None:
    """(48); the deg case uses wide smoothing and a 1 deg/s deadband so that the sampled
    loop is stable at 1 kHz and settles within the run."""
    controller = SmoothSlew(INERTIA, U0, **settings_, tanh_unit=unit, feedforward=False)
    target = Target(acceleration=FIG6_ACCEL)
    run = simulate(controller, target, FIG6_E0, FIG6_RATE0, INERTIA, dt, duration)
    assert dt < controller.max_stable_step()
    expected = steady_state_error(settings_["alpha"], FIG6_TARGET_TORQUE, U0, TANH_UNITS[unit])
    assert run.error[-1] == pytest.approx(expected, rel=0.02)
    assert run.torque[-1] == pytest.approx(FIG6_TARGET_TORQUE, rel=1e-3)


@pytest.mark.parametrize("accel", [U0 / INERTIA, -1.2 * U0 / INERTIA])
def test_unreachable_target_is_refused_at_plan(accel: float) -> None:
    controller = SmoothSlew(INERTIA, U0)
    with pytest.raises(UnreachableTargetError, match=f"{accel!r} rad/s"):
        controller.plan(0.0, Measurement(0.0, 0.0), Target(acceleration=accel))


@pytest.mark.parametrize("target", [5.0, -6.0])
def test_steady_state_error_refuses_an_unreachable_target(target):
    from spaceslew.control.tracking import steady_state_error
    from spaceslew.errors import UnreachableTargetError

    with pytest.raises(UnreachableTargetError, match="u0 = 5.0"):
        steady_state_error(0.9, target, 5.0)
