"""Two-body actuator limits, lateral damping and the TwoBodySlew on the rigid model."""

import json
import math

import numpy as np
import pytest

from spaceslew.control.base import Measurement, Target
from spaceslew.control.multibody import (
    CANTILEVER_BETA1_L,
    Actuators,
    TwoBodyMeasurement,
    TwoBodySlew,
    default_cutoff,
    flexible_only_limits,
    lateral_damping,
    lateral_damping_inputs,
    physical_limits,
    profile_inertia,
    scenario_limits,
    synchronized_limits,
)
from spaceslew.control.smooth import SmoothSlew
from spaceslew.errors import ParameterError
from spaceslew.params import R2P2Params
from spaceslew.reference.two_body import LATERAL, PHI, THETA_A, RigidTwoBody, simulate

# The default system with a wheel strong enough for both scenarios (with the default
# max_torque_a = 10 N*m, holding A during a flexible-only slew needs 18.4 N*m).
PARAMS = R2P2Params(max_torque_a=25.0)
CARRIAGE_KG = 2.0
SLEW_RAD = math.radians(10.0)


def reduced_mass(p):
    return p.mass_a * p.mass_b / (p.mass_a + p.mass_b)


def system_inertia(p):
    """kg*m^2, the rigid system about its centre of mass (denominator of eq 53)."""
    return p.inertia_a + p.inertia_b + reduced_mass(p) * (p.arm_a + p.arm_b) ** 2


@pytest.mark.parametrize("carriage", [0.0, CARRIAGE_KG])
def test_synchronized_limits_keep_phi_and_y_still(carriage):
    limits = synchronized_limits(PARAMS, carriage)
    model = RigidTwoBody.from_params(PARAMS, carriage)
    acc = model.accelerations(np.zeros(5), np.zeros(5), limits.map_inputs())
    assert abs(acc[PHI]) < 1e-9 and abs(acc[LATERAL]) < 1e-9
    assert acc[THETA_A] > 1e-3  # rad/s^2: the system does turn
    assert limits.U_A == PARAMS.max_torque_a


@pytest.mark.parametrize("carriage", [0.0, CARRIAGE_KG])
def test_synchronized_limits_rotate_the_nonlinear_model_rigidly(carriage):
    """Held at its limits for a whole slew's duration the system turns as one rigid body:
    the joint force then only has to supply B's tangential acceleration."""
    limits = synchronized_limits(PARAMS, carriage)
    model = RigidTwoBody.from_params(PARAMS, carriage)

    def policy(t, q, q_dot):
        return limits.map_inputs()

    _, states, _ = simulate(model, policy, np.zeros(5), np.zeros(5), 4.0, 0.01)
    assert states[-1, THETA_A] > SLEW_RAD
    assert np.abs(states[:, [PHI, LATERAL, 5 + PHI, 5 + LATERAL]]).max() < 1e-9


def test_synchronized_limits_match_eqs_52_to_54():
    p, limits = PARAMS, synchronized_limits(PARAMS)
    u_a_net = p.max_torque_a * p.inertia_a / system_inertia(p)  # eq (53)
    f_y = (p.arm_a + p.arm_b) * reduced_mass(p) * u_a_net / p.inertia_a  # eq (52)
    u_b = p.inertia_b / p.inertia_a * u_a_net + p.arm_b * f_y  # eq (54)
    assert limits.F_y == pytest.approx(f_y, rel=1e-12)
    assert limits.U_B == pytest.approx(u_b, rel=1e-12)
    assert limits.U_A - limits.U_B - p.arm_a * limits.F_y == pytest.approx(u_a_net, rel=1e-12)


@pytest.mark.parametrize("carriage", [0.0, CARRIAGE_KG])
def test_flexible_only_limits_hold_a_and_y(carriage):
    limits = flexible_only_limits(PARAMS, carriage)
    model = RigidTwoBody.from_params(PARAMS, carriage)
    acc = model.accelerations(np.zeros(5), np.zeros(5), limits.map_inputs())
    assert abs(acc[THETA_A]) < 1e-9 and abs(acc[LATERAL]) < 1e-9
    assert acc[PHI] > 1e-2  # rad/s^2: B does turn
    assert limits.U_B == PARAMS.max_torque_b


def test_flexible_only_limits_match_eqs_55_56():
    p, limits = PARAMS, flexible_only_limits(PARAMS)
    u_b = p.max_torque_b
    f_y = p.arm_b * p.mass_a * p.mass_b * u_b
    f_y /= p.inertia_b * p.mass_b + p.inertia_b * p.mass_a + p.arm_b**2 * p.mass_a * p.mass_b
    assert limits.F_y == pytest.approx(f_y, rel=1e-12)
    assert limits.U_A == pytest.approx(u_b + p.arm_a * f_y, rel=1e-12)


def test_profile_inertias():
    p = PARAMS
    assert profile_inertia(p, "synchronized") == pytest.approx(system_inertia(p), rel=1e-12)
    about_interface = p.inertia_b + reduced_mass(p) * p.arm_b**2
    assert profile_inertia(p, "flexible-only") == pytest.approx(about_interface, rel=1e-12)


def test_scenarios_beyond_physical_limits_are_refused():
    weak_wheel = R2P2Params(max_torque_a=10.0)  # flexible-only needs U_A = 18.4 N*m
    with pytest.raises(ParameterError, match=r"flexible-only.*U_A = 18\.3"):
        flexible_only_limits(weak_wheel)
    weak_joint = R2P2Params(max_torque_a=25.0, max_torque_b=5.0)  # synchronised: 8.5 N*m
    with pytest.raises(ParameterError, match=r"synchronized.*U_B = 8\.5.*max_torque_a <="):
        synchronized_limits(weak_joint)
    with pytest.raises(ParameterError, match="available: synchronized, flexible-only"):
        scenario_limits(PARAMS, "sideways")


def test_refusal_names_the_largest_admissible_limit():
    weak_wheel = R2P2Params(max_torque_a=10.0)
    message = ""
    try:
        flexible_only_limits(weak_wheel)
    except ParameterError as error:
        message = str(error)
    bound = float(message.split("max_torque_b <= ")[1].split()[0])
    fits = R2P2Params(max_torque_a=10.0, max_torque_b=bound * (1 - 1e-6))
    assert abs(flexible_only_limits(fits).U_A) <= 10.0


def test_lateral_damping_is_eq_57():
    assert lateral_damping(0.01, -0.02, 3.0) == pytest.approx(-2 * 3.0 * -0.02 - 9.0 * 0.01)
    assert lateral_damping(0.0, 1.0, 2.0, zeta=0.5) == pytest.approx(-2.0)
    with pytest.raises(ParameterError, match="omega_n"):
        lateral_damping(0.0, 0.0, 0.0)


@pytest.mark.parametrize("carriage", [0.0, CARRIAGE_KG])
def test_damping_inputs_accelerate_y_only(carriage):
    d = -0.3
    inputs = lateral_damping_inputs(PARAMS, d, carriage)
    acc = RigidTwoBody.from_params(PARAMS, carriage).linear_map() @ inputs.map_inputs()
    assert acc[LATERAL] == pytest.approx(d, rel=1e-12)
    assert abs(acc[THETA_A]) < 1e-15 and abs(acc[PHI]) < 1e-15


def test_damping_inputs_are_a_relative_translation():
    mu, d, p = reduced_mass(PARAMS), 0.2, PARAMS
    expected = Actuators(U_A=(p.arm_a + p.arm_b) * mu * d, U_B=p.arm_b * mu * d, F_y=mu * d)
    np.testing.assert_allclose(lateral_damping_inputs(PARAMS, d), expected, rtol=1e-12)


def test_default_cutoff_is_a_decade_below_the_clamped_appendage_mode():
    x = CANTILEVER_BETA1_L
    assert math.cos(x) * math.cosh(x) == pytest.approx(-1.0, abs=1e-14)
    p = PARAMS
    clamped = x**2 * math.sqrt(
        p.flexural_rigidity_b / (p.linear_density_b * p.appendage_length_b**4)
    )
    assert default_cutoff(p) == pytest.approx(0.1 * clamped, rel=1e-14)


def run_slew(scenario, y0=0.0, duration=12.0, dt=0.005, linear=False, carriage=0.0):
    """Closed loop on the rigid model; returns (t, states, commands) with commands (n, 3)
    in the order (U_A, U_B, F_y)."""
    controller = TwoBodySlew(PARAMS, scenario, carriage_mass=carriage)
    model = RigidTwoBody.from_params(PARAMS, carriage)
    q0 = np.zeros(5)
    q0[LATERAL] = y0
    controller.plan(0.0, TwoBodyMeasurement.from_state(q0, np.zeros(5)), SLEW_RAD)
    commands = []

    def policy(t, q, q_dot):
        measurement = TwoBodyMeasurement.from_state(q, q_dot)
        # record the law's command before the controller's safety clip, so the limit
        # checks below test the law, not the clip
        commands.append(Actuators.from_map_inputs(controller.law_command(t, measurement)))
        return controller(t, measurement).map_inputs()

    t, states, _ = simulate(model, policy, q0, np.zeros(5), duration, dt, linear=linear)
    return t, states, np.array(commands), controller


def assert_within_physical_limits(commands):
    bound = np.array(physical_limits(PARAMS))
    assert np.all(np.abs(commands) <= bound)


def single_body_angles(inertia, max_torque, duration, dt):
    """rad, the same smooth law slewing one rigid body (I theta_ddot = u), exact ZOH."""
    law = SmoothSlew(inertia, max_torque)
    law.plan(0.0, Measurement(0.0, 0.0), Target(angle=SLEW_RAD))
    n_steps = round(duration / dt)
    angles, angle, rate = np.empty(n_steps + 1), 0.0, 0.0
    for k in range(n_steps + 1):
        angles[k] = angle
        acceleration = law(k * dt, Measurement(angle, rate)) / inertia
        angle, rate = angle + rate * dt + 0.5 * acceleration * dt**2, rate + acceleration * dt
    return angles


def test_synchronized_slew_turns_both_bodies_as_one():
    t, states, commands, controller = run_slew("synchronized", carriage=CARRIAGE_KG)
    theta_b = states[:, THETA_A] + states[:, PHI]
    reference = single_body_angles(controller.inertia, PARAMS.max_torque_a, t[-1], t[1])
    np.testing.assert_allclose(theta_b, reference, rtol=0.0, atol=1e-9)
    assert abs(theta_b[-1] - SLEW_RAD) < 0.01 * SLEW_RAD
    assert np.abs(states[:, PHI]).max() < 1e-9  # rad
    assert np.abs(states[:, LATERAL]).max() < 1e-9  # m
    assert_within_physical_limits(commands)
    # the three actuators follow one profile in the ratios of their derived limits
    ratios = commands / np.array(controller.limits)
    np.testing.assert_allclose(ratios, ratios[:, :1] * np.ones(3), rtol=0.0, atol=1e-12)


def test_flexible_only_slew_turns_b_and_holds_a():
    t, states, commands, controller = run_slew("flexible-only")
    theta_b = states[:, THETA_A] + states[:, PHI]
    assert abs(theta_b[-1] - SLEW_RAD) < 0.01 * SLEW_RAD
    assert np.abs(states[:, THETA_A]).max() < 0.01 * SLEW_RAD
    assert_within_physical_limits(commands)


def test_flexible_only_slew_follows_the_single_body_profile_on_the_linear_model():
    t, states, _, controller = run_slew("flexible-only", linear=True)
    reference = single_body_angles(controller.inertia, PARAMS.max_torque_b, t[-1], t[1])
    np.testing.assert_allclose(states[:, PHI], reference, rtol=0.0, atol=1e-9)
    assert np.abs(states[:, THETA_A]).max() < 1e-12


def critically_damped(t, y0, omega):
    return y0 * (1.0 + omega * t) * np.exp(-omega * t)


def test_offset_decays_critically_on_the_linear_model():
    y0 = 0.01
    t, states, _, controller = run_slew("synchronized", y0=y0, duration=6.0, dt=1e-3, linear=True)
    expected = critically_damped(t, y0, controller.omega_n)
    # zero-order hold of d over dt delays the loop by dt/2: error O(omega dt) y0
    assert np.abs(states[:, LATERAL] - expected).max() < 2 * controller.omega_n * 1e-3 * y0
    assert np.abs(states[:, PHI]).max() < 1e-12


def test_offset_decays_without_overshoot_during_a_synchronized_slew():
    y0 = 0.01
    t, states, commands, controller = run_slew("synchronized", y0=y0)
    y = states[:, LATERAL]
    assert np.all(np.diff(y) <= 0.0)  # monotone: no overshoot
    assert y.min() >= 0.0
    settle = 7.0 / controller.omega_n  # (1 + x) e^-x < 1e-2 for x >= 6.64
    assert y[t >= settle].max() < 1e-2 * y0
    assert_within_physical_limits(commands)


def test_controller_settings_and_refusals():
    controller = TwoBodySlew(PARAMS, "flexible-only", smooth={"T1": 0.5})
    settings = json.loads(json.dumps(controller.settings()))
    assert settings["limit_U_B"] == PARAMS.max_torque_b
    assert settings["smooth_T1"] == 0.5
    assert settings["omega_n"] == pytest.approx(default_cutoff(PARAMS))
    with pytest.raises(ParameterError, match="flexible-only"):
        TwoBodySlew(R2P2Params(max_torque_a=10.0), "flexible-only")
    with pytest.raises(ParameterError, match="omega_n"):
        TwoBodySlew(PARAMS, omega_n=-1.0)
