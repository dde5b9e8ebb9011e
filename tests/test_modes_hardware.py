"""``spaceslew modes`` with hardware: the motor lag's gain is a first-order low pass in Hz
(1/sqrt(2) at its corner 1/(2 pi tau)), a mode aliases above the Nyquist frequency 1/(2T),
and damping ratios follow the [structure] list (the last value for later modes)."""

from __future__ import annotations

import math

import pytest

from spaceslew.cli.modes import hardware_columns
from spaceslew.params import Hardware
from spaceslew.params.hardware import ActuatorParams, SensorParams, StructureParams

MODAL_HZ = [0.0, 1.0, 4.0, 11.0, 21.0]


def test_the_motor_gain_is_half_power_at_its_corner():
    tau = 1.0 / (2.0 * math.pi * MODAL_HZ[2])  # corner at flexible mode 2
    columns = hardware_columns(
        Hardware(actuator=ActuatorParams(motor_time_constant=tau)), MODAL_HZ
    )
    gains = columns["motor_gain"]
    assert gains[0] is None and gains[2] == pytest.approx(1.0 / math.sqrt(2.0), rel=1e-12)
    assert gains[1] > gains[2] > gains[3] > gains[4]
    assert set(columns) == {"motor_gain"}  # ideal tables add nothing


def test_modes_above_nyquist_alias_and_damping_follows_the_list():
    period = 1.0 / (2.0 * 8.0)  # Nyquist 8 Hz: between modes 2 (4 Hz) and 3 (11 Hz)
    hardware = Hardware(
        structure=StructureParams(damping_ratio=(0.01, 0.02)),
        sensors=SensorParams(sample_period=period),
    )
    columns = hardware_columns(hardware, MODAL_HZ)
    assert columns["aliased"] == [None, False, False, True, True]
    assert columns["damping_ratio"] == [None, 0.01, 0.02, 0.02, 0.02]
