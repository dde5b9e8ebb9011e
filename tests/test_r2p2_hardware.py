"""The R2P2 two-body system as flown: the motors' drives, B's sensors and B's damping on
both plants, the plants' agreement under the hardware, the file tables and the CLI
(small models, short runs)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from spaceslew.cli import main
from spaceslew.control.multibody import Actuators
from spaceslew.errors import ParameterError
from spaceslew.models.damping import damped_eigenvalues
from spaceslew.models.two_body import r2p2_model
from spaceslew.params import (
    DEFAULT_R2P2,
    ActuatorParams,
    Hardware,
    SensorParams,
    StructureParams,
)
from spaceslew.r2p2.hardware import load_r2p2_file, wheel_a_inertia
from spaceslew.r2p2.plants import build_plant
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import rigid_time, run
from spaceslew.sim.actuator import build_drive
from spaceslew.studies.validate_r2p2 import (
    R2P2Thresholds,
    compare_r2p2,
    r2p2_cases,
    stiffened,
    validate_r2p2,
)
from spaceslew.suite import load

N_SEGMENTS = 2
CONTROL_DT = 2e-3  # s
#: The wheel and drive of docs/hardware.md's example, with bearing friction and a rate limit.
DRIVE = ActuatorParams(
    wheel_inertia=0.05,
    max_wheel_speed=600.0,
    motor_time_constant=0.02,
    max_torque_rate=200.0,
    coulomb_friction=0.005,
    viscous_friction=1e-4,
)
#: docs/hardware.md's example sensors (100 Hz, one sample late, 5 arcsec, tactical gyro).
SENSORS = SensorParams(
    sample_period=0.01,
    delay_samples=1,
    attitude_noise=2.4e-5,
    gyro_angle_random_walk=4.4e-5,
    gyro_bias_instability=4.8e-6,
)


def short(scenario: str = "flexible-only", plant: str = "rigid", **changes) -> R2P2Scenario:
    base = R2P2Scenario(
        scenario=scenario, plant=plant, n_segments=N_SEGMENTS, control_dt=CONTROL_DT
    )
    return base.with_(**{"duration": rigid_time(base) + 0.5, **changes})


def test_ideal_hardware_builds_nothing_and_changes_no_bit():
    ideal = Hardware(sensors=SensorParams(seed=7, gyro_bias_correlation_time=50.0))
    scenario = short(duration=0.4)
    for plant in ("rigid", "mujoco"):
        built = build_plant(scenario.with_(plant=plant, hardware=ideal))
        assert built.sensors is None
        before = run(scenario.with_(plant=plant))
        after = run(scenario.with_(plant=plant, hardware=ideal))
        for name, series in before.series.items():
            assert np.array_equal(series, after.series[name]), (plant, name)


@pytest.mark.parametrize("plant", ["rigid", "mujoco"])
def test_wheel_momentum_balance_closes_against_the_friction_impulse(plant):
    """A's wheel's angular momentum J_w (theta_A_dot + psi_dot) changes by exactly
    -sum (u_A + f) dt, the drive's torque and the bearing friction replayed from the
    recorded commands and wheel speeds, to 1e-9 of the friction impulse."""
    result = run(short(plant=plant, hardware=Hardware(actuator=DRIVE), duration=1.5))
    s = result.series
    j_w = wheel_a_inertia(DEFAULT_R2P2, DRIVE)
    drive = build_drive(DRIVE, DEFAULT_R2P2.max_torque_a, CONTROL_DT, j_w)
    torque = friction = 0.0
    for command, speed in zip(s["U_A"][:-1], s["wheel_speed"][:-1], strict=True):
        torque += drive.step(float(command), float(speed)) * CONTROL_DT
        friction += drive.friction * CONTROL_DT
    momentum = j_w * (s["rate_a"] + s["wheel_speed"])
    change = momentum[-1] - momentum[0]
    assert abs(friction) > 1e-4  # N*m*s: the friction acts
    assert abs(change + torque + friction) <= 1e-9 * abs(friction)
    assert np.max(np.abs(s["torque"] - s["torque_command"])) > 0.1  # the lag shapes U_B


def test_b_sensors_sample_and_delay_on_both_plants_and_fly_the_same_noise():
    late = Hardware(sensors=SensorParams(sample_period=0.01, delay_samples=1))
    noisy = Hardware(sensors=SensorParams(attitude_noise=1e-4, seed=3))
    steps = round(0.01 / CONTROL_DT)
    noise = {}
    for plant in ("rigid", "mujoco"):
        result = run(short(plant=plant, hardware=late, duration=0.6))
        k = np.arange(result.t.size)
        sample = np.maximum(k // steps - 1, 0) * steps  # step of the sample in use
        seen, truth = result.series["measured_angle"], result.hub_angle
        np.testing.assert_allclose(seen[steps:], truth[sample[steps:]], rtol=0, atol=1e-15)
        noisy_run = run(short(plant=plant, hardware=noisy, duration=0.6))
        noise[plant] = noisy_run.series["measured_angle"] - noisy_run.hub_angle
        assert 0.5e-4 < np.std(noise[plant]) < 2e-4  # rad: the attitude noise
    np.testing.assert_allclose(noise["rigid"], noise["mujoco"], rtol=0, atol=1e-15)


def test_mujoco_b_damping_gives_every_flexible_mode_its_ratio_and_keeps_the_timestep():
    structure = StructureParams(damping_ratio=(0.005, 0.01, 0.02))
    damped = r2p2_model(DEFAULT_R2P2, 4, structure=structure)
    assert damped.opt.timestep == r2p2_model(DEFAULT_R2P2, 4).opt.timestep
    lam = damped_eigenvalues(damped)
    flexible = lam[(np.abs(lam) > 1e-6) & (lam.imag > 0)]
    flexible = flexible[np.argsort(np.abs(flexible))]
    zeta = -flexible.real / np.abs(flexible)
    targets = [structure.ratio(i) for i in range(1, zeta.size + 1)]
    np.testing.assert_allclose(zeta, targets, rtol=1e-6)
    rigid = lam[np.abs(lam) <= 1e-6]
    assert rigid.size == 2 * 6  # A's x, y, theta, the slide, the gimbal, the wheel: undamped


@pytest.fixture(scope="module")
def stiff_case():
    """The flexible-only slew on a stiffened B, ideal on both plants."""
    case = r2p2_cases(stiffened(DEFAULT_R2P2), N_SEGMENTS, CONTROL_DT)["flexible-only"]
    case = case.with_(duration=rigid_time(case))
    return case, {p: run(case.with_(plant=p)) for p in ("mujoco", "rigid")}


def test_plants_agree_under_the_hardware_on_a_stiffened_b(stiff_case):
    """docs/hardware.md's example hardware with friction and a rate limit: B within
    2e-3 deg on the two plants (measured 5e-4 deg), A's wheel within 1 % of its peak."""
    case, ideal = stiff_case
    hardware = Hardware(StructureParams(damping_ratio=0.005), DRIVE, SENSORS)
    flown = {p: [run(case.with_(plant=p, hardware=hardware))] for p in ideal}
    checks = compare_r2p2("flexible-only", ideal, flown, R2P2Thresholds())
    assert all(c.passed for c in checks if c.counted), [(c.quantity, c.value) for c in checks]
    angle = next(c for c in checks if c.quantity.startswith("B's angle"))
    assert angle.value < 2e-3  # deg


def test_validate_r2p2_reports_the_hardware_and_its_seeds(stiff_case):
    case, _ = stiff_case
    quiet = Hardware(actuator=ActuatorParams(motor_time_constant=0.02))
    report = validate_r2p2(quiet, cases={"flexible-only": case.with_(duration=0.3)})
    assert report.seeds == [0] and report.hardware == quiet.to_dict()
    assert [c.case for c in report.checks] == ["flexible-only"] * 5


def test_hardware_flown_differently_on_the_plants_fails(stiff_case):
    case, ideal = stiff_case
    lagged = Hardware(actuator=ActuatorParams(motor_time_constant=0.02))
    slower = Hardware(actuator=ActuatorParams(motor_time_constant=0.03))
    flown = {
        "mujoco": [run(case.with_(plant="mujoco", hardware=lagged))],
        "rigid": [run(case.with_(plant="rigid", hardware=slower))],
    }
    checks = {
        c.quantity.split(" (")[0]: c for c in compare_r2p2("f", ideal, flown, R2P2Thresholds())
    }
    assert not checks["B's angle difference"].passed


def test_the_suite_takes_hardware_and_the_drive_shapes_the_action():
    env = load("r2p2_synchronized", n_segments=N_SEGMENTS, hardware=Hardware(actuator=DRIVE))
    env.reset()
    env.step(np.array([10.0, 4.0, 2.0]))
    applied = env.physics.named.data.ctrl
    assert (
        0.0 < applied["U_A"] < 10.0 and 0.0 < applied["U_B"] < 4.0 and 0.0 < applied["F_y"] < 2.0
    )
    with pytest.raises(ParameterError, match="not both"):
        load("r2p2_synchronized", hardware=Hardware(), actuator=DRIVE)


def test_a_deadband_beyond_a_torque_motor_is_refused():
    with pytest.raises(ParameterError, match="deadband"):
        short(hardware=Hardware(actuator=ActuatorParams(deadband=DEFAULT_R2P2.max_torque_b)))


def test_cli_reads_the_hardware_tables_beside_r2p2(tmp_path, capsys):
    path = tmp_path / "r2p2.toml"
    path.write_text(
        "[r2p2]\nmax_torque_b = 10.0\n[actuator]\nmotor_time_constant = 0.02\n"
        "[sensors]\nsample_period = 0.01\ndelay_samples = 1\n",
        encoding="utf-8",
    )
    params, hardware = load_r2p2_file(path)
    assert hardware.actuator.motor_time_constant == 0.02 and hardware.sensors.delay_samples == 1
    out = tmp_path / "run"
    argv = ["r2p2", "--scenario", "synchronized", "--plant", "rigid", "--params", str(path)]
    argv += ["--control-dt", "0.002", "--duration", "0.4", "--quiet", "--json", "--out", str(out)]
    assert main(argv) == 0
    capsys.readouterr()
    metadata = json.loads((out / "summary.json").read_text())["metadata"]
    assert metadata["hardware"] == hardware.to_dict()
    bad = tmp_path / "bad.toml"
    bad.write_text("[spacecraft]\nhub_inertia = 10.0\n", encoding="utf-8")
    assert main(["r2p2", "--scenario", "synchronized", "--params", str(bad)]) == 2
    assert "an R2P2 file holds" in capsys.readouterr().err


def test_the_law_command_is_recorded_beside_the_applied_torque():
    lag = Hardware(actuator=ActuatorParams(motor_time_constant=0.02))
    result = run(short(scenario="synchronized", hardware=lag, duration=0.3))
    s = result.series
    assert np.array_equal(s["torque_command"], s["U_B"])
    tau, dt = 0.02, CONTROL_DT
    first = s["U_B"][0] * (1.0 - tau / dt * -math.expm1(-dt / tau))  # the lag's first mean
    assert s["torque"][0] == pytest.approx(first, rel=1e-12)
    assert Actuators._fields == ("U_A", "U_B", "F_y")


@pytest.mark.parametrize("plant", ["rigid", "mujoco"])
def test_a_10_hz_star_tracker_beside_a_100_hz_gyro_on_b(plant):
    rates = Hardware(sensors=SensorParams(attitude_sample_period=0.1, gyro_sample_period=0.01))
    result = run(short("synchronized", plant, hardware=rates, duration=0.5))  # t_rigid 2.3 s
    k = np.arange(result.t.size)
    attitude, gyro = round(0.1 / CONTROL_DT), round(0.01 / CONTROL_DT)
    seen = result.series["measured_angle"]
    np.testing.assert_array_equal(seen, result.hub_angle[k // attitude * attitude])
    held = result.series["measured_rate"]
    assert np.unique(held[:gyro]).size == 1 and held[gyro] != held[0]  # a new gyro sample
    slow = Hardware(sensors=SensorParams(attitude_sample_period=0.2))  # > t_rigid / 20
    with pytest.raises(ParameterError, match="attitude_sample_period"):
        run(short("synchronized", plant, hardware=slow))
