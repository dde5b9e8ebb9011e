"""The reaction wheel's drive (spaceslew.sim.actuator) in both plants and both batch plants.

Measured physics: the wheel's speed limit, the motor lag's step response against
1 - exp(-t/tau), the rate limit's slope, quantisation and deadband, the angular impulse
on the hub against the applied torque, and the conservation of hub + wheel momentum in
MuJoCo; plus the bypass of the ideal actuator (bit-identical).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.models.mjcf import spacecraft_spec
from spaceslew.params import DEFAULT_SPACECRAFT, ActuatorParams, Hardware, wheel_spin_inertia
from spaceslew.sim.actuator import build_batch_drive, build_drive
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.sim.batch_mujoco import BatchMujocoPlant
from spaceslew.sim.plants import ModalReferencePlant, MujocoPlant
from spaceslew.sim.results import ACTUATOR_SERIES, RESULT_FILE, load_result, save_result
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

CRAFT = DEFAULT_SPACECRAFT
U0 = CRAFT.max_torque  # N*m
DT = 1e-3  # s, the default control period
SEGMENTS = 2  # MuJoCo segments: the drive and the wheel do not need a fine chain
#: Rounding of a recurrence of at most a few thousand float steps (each ~1 ulp, 2.2e-16):
#: the tolerance of "exact at the samples".
EXACT = 1e-12


def _plant(kind: str, actuator: ActuatorParams, craft=CRAFT):
    if kind == "mujoco":
        return MujocoPlant(craft, Target(), 0.0, 0.0, DT, n_segments=SEGMENTS, actuator=actuator)
    return ModalReferencePlant(craft, Target(), 0.0, 0.0, DT, actuator=actuator)


def _drive_open_loop(plant, command: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(applied torque per period N*m, wheel speed at each sample rad/s) for a held command."""
    plant.reset()
    applied, speed = [], []
    for _ in range(steps):
        speed.append(plant.sample().wheel_speed)
        applied.append(plant.applied_torque(command))
        plant.step(command)
    speed.append(plant.sample().wheel_speed)
    return np.array(applied), np.array(speed)


# -- the wheel's speed limit -------------------------------------------------------------


@pytest.mark.parametrize("kind", ["modal", "mujoco"])
def test_a_wheel_started_near_its_limit_stops_accelerating_at_the_limit(kind: str) -> None:
    limit = 50.0  # rad/s
    start = -45.0  # rad/s: +u0 on the hub drives the wheel to -limit in ~0.05 s
    actuator = ActuatorParams(max_wheel_speed=limit, initial_wheel_speed=start)
    applied, speed = _drive_open_loop(_plant(kind, actuator), U0, 300)
    j_w = wheel_spin_inertia(CRAFT, actuator)
    # the wheel's relative acceleration under +u0 (rigid): -u0 (1/J_w + 1/I)
    per_period = U0 * DT * (1.0 / j_w + 1.0 / CRAFT.total_inertia)  # rad/s
    first = int(np.argmax(speed <= -limit))
    assert first > 0 and np.all(applied[:first] == U0)  # full torque up to the limit
    assert -limit - per_period <= speed[first] <= -limit  # passed by less than a period's
    assert np.all(applied[first:] == 0.0)  # then no torque spins it faster
    assert speed.min() >= -limit - per_period
    # without the limit the same command takes it far beyond (the test can fail)
    free = _drive_open_loop(_plant(kind, replace(actuator, max_wheel_speed=0.0)), U0, 300)[1]
    assert free[-1] < -limit - 10.0


@pytest.mark.parametrize("kind", ["modal", "mujoco"])
def test_at_the_limit_a_torque_that_slows_the_wheel_still_acts(kind: str) -> None:
    actuator = ActuatorParams(max_wheel_speed=50.0, initial_wheel_speed=-50.0)
    applied, speed = _drive_open_loop(_plant(kind, actuator), -U0, 20)
    assert np.all(applied == -U0)
    assert np.all(np.diff(speed) > 0.0)  # -u on the hub spins the wheel towards 0


def test_the_batch_plants_hold_each_wheel_at_its_own_limit() -> None:
    limits = np.array([50.0, 60.0])
    actuators = [ActuatorParams(max_wheel_speed=w, initial_wheel_speed=-45.0) for w in limits]
    zeros = np.zeros(2)
    for plant in (
        BatchModalPlant([CRAFT] * 2, zeros, zeros, DT, actuator=actuators),
        BatchMujocoPlant([CRAFT] * 2, zeros, zeros, DT, SEGMENTS, threads=1, actuator=actuators),
    ):
        plant.reset()
        lowest = plant.wheel_speed()
        for _ in range(300):
            plant.step(np.full(2, U0))
            lowest = np.minimum(lowest, plant.wheel_speed())
        per_period = U0 * DT * (1.0 / wheel_spin_inertia(CRAFT, actuators[0]) + 1.0 / 30.0)
        assert np.all(lowest >= -limits - per_period), plant.name
        assert np.all(lowest <= -limits), plant.name  # both reached their limit


# -- the drive's shaping of the command ------------------------------------------------


def _applied(actuator: ActuatorParams, commands: np.ndarray) -> np.ndarray:
    drive = build_drive(actuator, U0, DT)
    return np.array([drive.step(float(c), 0.0) for c in commands])


def test_motor_lag_step_response_is_one_minus_exp_at_the_samples() -> None:
    tau = 0.02  # s
    drive = build_drive(ActuatorParams(motor_time_constant=tau), U0, DT)
    command = 0.8 * U0
    n = 200
    means, states = [], [drive.state.torque]
    for _ in range(n):
        means.append(drive.step(command, 0.0))
        states.append(drive.state.torque)
    t = DT * np.arange(n + 1)
    # the motor torque at the samples: u_c (1 - exp(-t/tau))
    np.testing.assert_allclose(states, command * -np.expm1(-t / tau), rtol=EXACT, atol=0.0)
    # the torque applied over each period is the step response's mean over it: the
    # integral of u_c (1 - exp(-t/tau)) is u_c (t - tau (1 - exp(-t/tau)))
    integral = command * (t + tau * np.expm1(-t / tau))
    # (the reference differences lose ~log10(n) digits to cancellation: still within EXACT)
    np.testing.assert_allclose(means, np.diff(integral) / DT, rtol=EXACT, atol=0.0)


def _ramp_integral(t: np.ndarray, start: float, end: float, rate: float, t0: float) -> np.ndarray:
    """N*m*s, the integral from t0 of a command ramping at ``rate`` from ``start`` to
    ``end`` from t0 on, then held."""
    t1 = abs(end - start) / rate  # s, the ramp's length
    tau = np.clip(t - t0, 0.0, None)
    slope = np.sign(end - start) * rate
    on_ramp = np.minimum(tau, t1)
    return start * on_ramp + slope * on_ramp**2 / 2.0 + end * np.clip(tau - t1, 0.0, None)


def test_rate_limit_ramps_the_torque_continuously_at_the_rate_limit() -> None:
    """The period means of the ramp at R from 0 to u0 (25 periods), then of the ramp from
    u0 to -u0 after period 30: exactly the continuous ramp's, not a staircase."""
    rate = 200.0  # N*m/s
    commands = np.r_[np.full(30, U0), -np.full(60, U0)]
    applied = _applied(ActuatorParams(max_torque_rate=rate), commands)
    edges = np.arange(91) * DT
    up = _ramp_integral(edges[:31], 0.0, U0, rate, 0.0)
    down = up[-1] + _ramp_integral(edges[30:], U0, -U0, rate, 30 * DT)
    expected = np.diff(np.r_[up, down[1:]]) / DT
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-13)
    assert applied[0] == pytest.approx(rate * DT / 2.0, rel=EXACT)  # half the first step
    assert np.all(applied[25:30] == U0)  # held at the (saturated) command


def test_rate_limit_through_the_motor_lag_is_the_exact_ode_solution() -> None:
    """tau x' = r(t) - x with r the continuous ramp: the period means and the lag state
    against an independent tight integration (solve_ivp, rtol 1e-12)."""
    from scipy.integrate import solve_ivp

    rate, tau, n = 150.0, 0.02, 60
    actuator = ActuatorParams(max_torque_rate=rate, motor_time_constant=tau)
    commands = np.r_[np.full(20, 4.0), np.full(20, -1.0), np.full(20, 0.3)]
    applied = _applied(actuator, commands)

    edges = np.arange(n + 1) * DT
    targets, r = [], 0.0
    for c in commands:
        r = float(np.clip(c, r - rate * DT, r + rate * DT))
        targets.append(r)
    starts = np.r_[0.0, targets[:-1]]

    def ramp(t: float) -> float:
        k = min(int(t / DT), n - 1)
        s = t - k * DT
        step = targets[k] - starts[k]
        return starts[k] + np.sign(step) * min(rate * s, abs(step))

    sol = solve_ivp(
        lambda t, y: [(ramp(t) - y[0]) / tau, y[0]], (0.0, n * DT), [0.0, 0.0],
        t_eval=edges, rtol=1e-12, atol=1e-15, max_step=DT / 20,
    )  # fmt: skip
    np.testing.assert_allclose(applied, np.diff(sol.y[1]) / DT, rtol=0.0, atol=1e-9)


def test_quantisation_rounds_to_the_nearest_quantum() -> None:
    quantum = 0.1  # N*m
    commands = np.linspace(-1.234, 1.234, 401)
    applied = _applied(ActuatorParams(torque_quantum=quantum), commands)
    steps = applied / quantum
    np.testing.assert_allclose(steps, np.rint(steps), atol=1e-9)  # whole quanta
    assert np.max(np.abs(applied - commands)) <= quantum / 2 + 1e-12
    assert np.all(np.diff(applied) >= 0.0)  # monotone


def test_deadband_zeroes_small_commands_only() -> None:
    band = 0.05  # N*m
    commands = np.array([-0.2, -0.05, -0.0499, 0.0, 0.03, 0.0499, 0.05, 1.0, 9.0])
    applied = _applied(ActuatorParams(deadband=band), commands)
    expected = np.where(np.abs(commands) < band, 0.0, np.clip(commands, -U0, U0))
    assert np.array_equal(applied, expected)


def test_saturation_after_quantisation_and_the_path_order() -> None:
    # 4.96 quantised by 0.1 is 5.0 = u0; 5.04 rounds to 5.0 too; 7.3 saturates at u0
    applied = _applied(
        ActuatorParams(torque_quantum=0.1, deadband=4.97), np.array([4.96, 5.04, 7.3])
    )
    assert np.array_equal(applied, [0.0, U0, U0])  # the deadband acts before the quantum


def test_batch_drive_is_the_single_drive_bit_for_bit() -> None:
    actuators = [
        ActuatorParams(motor_time_constant=0.02, max_torque_rate=300.0, max_wheel_speed=5.0),
        ActuatorParams(),  # ideal, in a mixed batch: passes its command through
        ActuatorParams(torque_quantum=0.07, deadband=0.2),
    ]
    rng = np.random.default_rng(1)
    commands = rng.uniform(-7.0, 7.0, (300, 3))
    speeds = rng.uniform(-6.0, 6.0, (300, 3))
    batch = build_batch_drive(actuators, [U0] * 3, DT)
    together = np.array([batch.step(c, w) for c, w in zip(commands, speeds, strict=True)])
    for i, actuator in enumerate(actuators):
        drive = build_drive(actuator, U0, DT)
        if drive is None:
            assert np.array_equal(together[:, i], commands[:, i])
            continue
        alone = [
            drive.step(float(c), float(w))
            for c, w in zip(commands[:, i], speeds[:, i], strict=True)
        ]
        assert np.array_equal(together[:, i], alone)


# -- the plants: impulse, momentum, records ----------------------------------------------

HARDWARE = Hardware(
    actuator=ActuatorParams(
        motor_time_constant=0.02, max_torque_rate=100.0, torque_quantum=0.01, deadband=0.02,
        initial_wheel_speed=30.0,
    )
)  # fmt: skip


def test_modal_hub_impulse_is_the_applied_torque_integral() -> None:
    plant = _plant("modal", HARDWARE.actuator)
    plant.reset()
    model = plant.model
    root = 1.0 / model.mode_shapes[0, 0]  # sqrt(I): the rigid mode per unit hub rotation
    total = 0.0
    for k in range(400):
        command = U0 * math.sin(0.02 * k)
        total += plant.applied_torque(command) * DT
        plant.step(command)
    momentum = root * plant.plant.eta_dot[0]  # kg*m^2/s, the structure's angular momentum
    assert momentum == pytest.approx(total, rel=1e-12)


def test_mujoco_hub_and_wheel_momentum_conserved_and_impulse_exact() -> None:
    plant = _plant("mujoco", HARDWARE.actuator)
    plant.reset()
    physics = plant.physics
    total0 = physics.total_angular_momentum()
    assert total0 != 0.0  # the wheel spins at 30 rad/s from the start
    structure0 = physics.structure().angular_momentum[2]
    impulse, ctrl = 0.0, []
    for k in range(400):
        command = U0 * math.sin(0.02 * k)
        expected = plant.applied_torque(command)
        plant.step(command)
        ctrl.append((expected, float(physics.data.ctrl[0])))
        impulse += expected * DT
    recorded, applied = np.array(ctrl).T
    assert np.array_equal(recorded, applied)  # the record is what MuJoCo applied
    # MuJoCo's RK4 about a fixed axis keeps both to round-off (measured: ~1e-14)
    assert physics.total_angular_momentum() == pytest.approx(total0, rel=EXACT)
    structure = physics.structure().angular_momentum[2] - structure0
    assert structure == pytest.approx(impulse, rel=EXACT)


@pytest.mark.parametrize("plant", ["modal", "mujoco"])
def test_a_run_records_command_applied_torque_and_wheel_speed(plant: str) -> None:
    scenario = rest_to_rest(15.0, plant=plant, law="bang-bang", settings={}, n_segments=SEGMENTS)
    scenario = replace(scenario, hardware=HARDWARE, duration=3.0)
    result = run(scenario)
    command, torque = result.torque_command, result.torque
    assert not np.array_equal(command, torque)
    assert np.max(np.abs(torque)) <= U0
    assert result.wheel_speed[0] == pytest.approx(30.0)
    # the wheel's absolute rate (relative speed + hub rate) falls by the applied torque's
    # impulse over J_w: the wheel is a free rotor driven by -u alone
    j_w = wheel_spin_inertia(CRAFT, HARDWARE.actuator)
    absolute = result.wheel_speed + result.hub_rate
    expected = absolute[0] - np.concatenate(([0.0], np.cumsum(torque[:-1]) * DT)) / j_w
    scale = np.max(np.abs(expected))  # rad/s: round-off is relative to the largest rate
    np.testing.assert_allclose(absolute, expected, rtol=0.0, atol=EXACT * scale)


# -- the ideal actuator is bypassed ------------------------------------------------------


def test_the_default_actuator_is_no_drive_and_the_same_model() -> None:
    assert build_drive(ActuatorParams(), U0, DT) is None
    assert build_batch_drive([ActuatorParams()] * 3, [U0] * 3, DT) is None
    default = spacecraft_spec(CRAFT, SEGMENTS).to_xml()
    inertia = wheel_spin_inertia(CRAFT, ActuatorParams())
    assert spacecraft_spec(CRAFT, SEGMENTS, wheel_inertia=inertia).to_xml() == default
    other = spacecraft_spec(CRAFT, SEGMENTS, wheel_inertia=2.0 * inertia).to_xml()
    assert other != default


@pytest.mark.parametrize("plant", ["modal", "mujoco"])
def test_the_ideal_actuator_records_the_command_as_the_torque(plant: str) -> None:
    scenario = rest_to_rest(15.0, plant=plant, law="bang-bang", settings={}, n_segments=SEGMENTS)
    ideal = run(replace(scenario, duration=2.0))
    assert np.array_equal(ideal.torque, ideal.torque_command)
    # a wheel of another inertia, started spinning, is still the ideal torque source:
    # the modal hub does not see the wheel at all
    other = Hardware(actuator=ActuatorParams(wheel_inertia=0.2, initial_wheel_speed=10.0))
    spun = run(replace(scenario, duration=2.0, hardware=other))
    assert spun.wheel_speed[0] == pytest.approx(10.0)
    if plant == "modal":
        for name in ("hub_angle", "hub_rate", "torque", "elastic_energy"):
            assert np.array_equal(spun.series[name], ideal.series[name]), name


def test_a_result_saved_before_the_actuator_series_loads_with_them_rebuilt(tmp_path) -> None:
    result = run(
        replace(rest_to_rest(15.0, plant="modal", law="bang-bang", settings={}), duration=3.0)
    )
    save_result(result, tmp_path / "new")
    with np.load(tmp_path / "new" / RESULT_FILE) as data:
        old = {k: data[k] for k in data.files if k not in ACTUATOR_SERIES}
    (tmp_path / "old").mkdir()
    np.savez_compressed(tmp_path / "old" / RESULT_FILE, **old)
    loaded = load_result(tmp_path / "old")
    assert np.array_equal(loaded.torque_command, result.torque)
    scale = np.max(np.abs(result.wheel_speed))
    np.testing.assert_allclose(loaded.wheel_speed, result.wheel_speed, rtol=0, atol=EXACT * scale)
    assert scale > 10.0  # the wheel took the slew's momentum: a real comparison


@pytest.mark.parametrize("plant", ["modal", "mujoco"])
def test_batch_runs_match_single_runs_through_the_actuator(plant: str) -> None:
    from spaceslew.studies.batched import batch_metrics

    # the smooth law: bang-bang's chattering makes round-off visible in its sign changes
    base = rest_to_rest(15.0, plant=plant, settings=dict(FIG3_SETTINGS), n_segments=SEGMENTS)
    lagged = Hardware(actuator=ActuatorParams(motor_time_constant=0.05, max_wheel_speed=60.0))
    scenarios = [replace(base, duration=3.0, hardware=h) for h in (HARDWARE, lagged, Hardware())]
    together = batch_metrics(scenarios, threads=1)
    for scenario, row in zip(scenarios, together, strict=True):
        alone = run(scenario).metrics()
        assert row["peak_torque"] == pytest.approx(alone["peak_torque"], rel=1e-9)
        assert row["torque_sign_changes"] == alone["torque_sign_changes"]
        assert row["final_error_deg"] == pytest.approx(alone["final_error_deg"], rel=1e-6)


def test_the_dm_control_suite_task_steps_through_the_drive() -> None:
    from spaceslew.suite import load

    actuator = ActuatorParams(motor_time_constant=0.02, initial_wheel_speed=-3.0)
    env = load("rest_to_rest", n_segments=SEGMENTS, actuator=actuator)
    first = env.reset()
    assert first.observation["wheel_speed"][0] == pytest.approx(-3.0)
    env.step(np.array([U0]))  # from rest: the period's mean of the lag's step response
    a = math.exp(-DT / 0.02)
    assert env.physics.data.ctrl[0] == pytest.approx(U0 * (1.0 - 0.02 / DT * (1.0 - a)), rel=EXACT)
    env.reset()  # a new episode starts the motor at rest again
    env.step(np.array([U0]))
    assert env.physics.data.ctrl[0] == pytest.approx(U0 * (1.0 - 0.02 / DT * (1.0 - a)), rel=EXACT)
