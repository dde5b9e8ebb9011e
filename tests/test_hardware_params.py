"""Issue 16: the hardware tables of a spacecraft file, their rules and their round trip."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from spaceslew.errors import ParameterError
from spaceslew.params import (
    DEFAULT_SPACECRAFT,
    IDEAL_HARDWARE,
    ActuatorParams,
    Hardware,
    SensorParams,
    StructureParams,
    load_spacecraft_file,
    spacecraft_file_text,
)

FLOWN = Hardware(
    structure=StructureParams(damping_ratio=(0.005, 0.01)),
    actuator=ActuatorParams(max_wheel_speed=600.0, initial_wheel_speed=-550.0),
    sensors=SensorParams(sample_period=0.01, delay_samples=2, gyro_bias=-1e-5, seed=7),
)


def test_a_spacecraft_file_round_trips_with_its_hardware(tmp_path: Path) -> None:
    path = tmp_path / "flown.toml"
    path.write_text(spacecraft_file_text(DEFAULT_SPACECRAFT, FLOWN))
    assert load_spacecraft_file(path) == (DEFAULT_SPACECRAFT, FLOWN)
    assert not FLOWN.is_ideal and IDEAL_HARDWARE.is_ideal


def test_missing_tables_are_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "sensors.toml"
    path.write_text("[sensors]\nattitude_noise = 1e-5\n")
    spacecraft, hardware = load_spacecraft_file(path)
    assert spacecraft == DEFAULT_SPACECRAFT
    assert hardware.structure.is_ideal and hardware.actuator.is_ideal
    assert hardware.sensors.attitude_noise == 1e-5 and not hardware.is_ideal


def test_damping_ratio_of_later_modes_is_the_last_given() -> None:
    structure = StructureParams(damping_ratio=(0.005, 0.01))
    assert [structure.ratio(i) for i in (1, 2, 3, 7)] == [0.005, 0.01, 0.01, 0.01]
    assert StructureParams(damping_ratio=0.02).damping_ratio == (0.02,)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[structure]\ndamping_ratio = 1.0\n", "damping_ratio must satisfy 0 <= zeta < 1"),
        ("[structure]\ndamping_ratio = []\n", "non-empty"),
        ("[actuator]\nmotor_time_constant = -0.1\n", "motor_time_constant must be >= 0"),
        ("[actuator]\nmax_wheel_speed = 10.0\ninitial_wheel_speed = 11.0\n", "beyond"),
        ("[actuator]\nwheel_inertia = 1e20\n", "PARAM_RANGE"),
        ("[sensors]\ndelay_samples = 0.5\n", "delay_samples must be an integer"),
        ("[sensors]\ndelay_samples = 100000\n", "delay_samples must be <= 10000"),
        ("[sensors]\nattitude_noise = nan\n", "attitude_noise must be finite"),
        ("[sensors]\nsample_rate = 10.0\n", "unknown key"),
        ("[sensor]\nseed = 1\n", "unknown table"),
        ("", "it is empty"),
    ],
)
def test_bad_hardware_is_one_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message) as caught:
        load_spacecraft_file(path)
    assert "\n" not in str(caught.value)


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spaceslew", *args], capture_output=True, text=True, timeout=120
    )


def test_a_command_that_flies_no_hardware_refuses_it(tmp_path: Path) -> None:
    path = tmp_path / "flown.toml"
    path.write_text(spacecraft_file_text(DEFAULT_SPACECRAFT, FLOWN))
    done = _cli("figures", "--spacecraft", str(path), "--out", str(tmp_path / "figs"))
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "[actuator]" in done.stderr


def test_a_run_heading_names_the_hardware_that_is_not_ideal() -> None:
    from spaceslew.params.hardware import describe_hardware

    assert describe_hardware(IDEAL_HARDWARE.to_dict()) == "ideal"
    text = describe_hardware(FLOWN.to_dict())
    assert text.startswith("[structure] damping_ratio [0.005, 0.01]; [actuator] ")
    assert "max_wheel_speed 600.0 rad/s" in text and "initial_wheel_speed -550.0 rad/s" in text
    assert "sample_period 0.01 s" in text and "seed 7" in text  # a noisy run's seed
    assert "deadband" not in text  # defaults are not named
    assert "seed" not in describe_hardware(Hardware(structure=FLOWN.structure).to_dict())


@pytest.mark.parametrize(
    ("actuator", "message"),
    [({"deadband": 5.0}, "deadband = 5.0 N\\*m must be < max_torque"),
     ({"torque_quantum": 6.0}, "torque_quantum = 6.0 N\\*m must be <= max_torque")],
)  # fmt: skip
def test_an_actuator_that_can_give_no_torque_is_refused(
    tmp_path: Path, actuator: dict, message: str
) -> None:
    from spaceslew.sim.scenario import Scenario

    path = tmp_path / "dead.toml"
    path.write_text(
        spacecraft_file_text(DEFAULT_SPACECRAFT, Hardware.from_dict({"actuator": actuator}))
    )
    with pytest.raises(ParameterError, match=message):
        load_spacecraft_file(path)
    with pytest.raises(ParameterError, match=message):
        Scenario(hardware=Hardware.from_dict({"actuator": actuator}))
    with pytest.raises(ParameterError, match="hardware must be a Hardware"):
        Scenario(hardware={"actuator": actuator})  # type: ignore[arg-type]


@pytest.mark.parametrize("name", sorted(SensorParams.PLAUSIBLE))
def test_an_implausible_sensor_noise_is_refused_naming_its_key(name) -> None:
    """A noise or bias beyond ten times the coarsest sensor flown is a unit slip: refused
    in one line naming the key (just inside the bound it is accepted)."""
    largest = SensorParams.PLAUSIBLE[name]
    SensorParams(sample_period=0.01, **{name: largest})
    with pytest.raises(ParameterError, match=rf"\[sensors\] {name} = .* is beyond"):
        SensorParams(sample_period=0.01, **{name: 1.01 * largest})
