"""The ideal hardware (no damping, the ideal actuator, perfect sensors) leaves every
result bit-identical to the results made before the hardware models existed.

``tests/golden/ideal_hardware.json`` holds the SHA-256 digest of every array of the runs
of :mod:`ideal_hardware_runs`, made on the commit that added the hardware parameters and
before any model used them, for each numerical stack they were made on
(:mod:`golden_check`). Each run is repeated here with the default hardware and with
hardware tables that spell the ideal values out (a seed and a correlation time that an
ideal sensor never uses, zero limits): on such a stack all must give the same bytes; on
any other, every series must stay within :data:`golden_check.RTOL` of the arrays stored
in ``ideal_hardware.npz`` (the bang-bang run up to its first torque reversal, as in
tests/test_golden_outputs.py).
"""

from __future__ import annotations

import json

import pytest
from golden_check import (
    GOLDEN_DIR,
    assert_within_tolerance,
    current_stack,
    digest,
    digests_for,
    stored_arrays,
)
from ideal_hardware_runs import RUNS

from spaceslew.params import ActuatorParams, Hardware, SensorParams, StructureParams

GOLDEN = json.loads((GOLDEN_DIR / "ideal_hardware.json").read_text())
STORED = stored_arrays("ideal_hardware")
#: The runs set one BLAS thread themselves (ideal_hardware_runs).
DIGESTS = digests_for(GOLDEN, current_stack(blas_threads=1))

#: The ideal hardware, spelled out: values an ideal part ignores.
SPELLED_OUT = Hardware(
    structure=StructureParams(damping_ratio=(0.0, 0.0)),
    actuator=ActuatorParams(),
    sensors=SensorParams(seed=12345, gyro_bias_correlation_time=7.0),
)


@pytest.mark.parametrize("hardware", [None, SPELLED_OUT], ids=["default", "spelled-out"])
@pytest.mark.parametrize("name", sorted(RUNS))
def test_ideal_hardware_is_bit_identical(name: str, hardware: Hardware | None) -> None:
    assert SPELLED_OUT.is_ideal
    overrides = {} if hardware is None else {"hardware": hardware}
    arrays = RUNS[name](**overrides)
    # Series added since (torque_command, measured_*, wheel_speed, ...) are checked by
    # their own tests; every array the golden run had must keep its bytes.
    if DIGESTS is not None:
        assert {key: digest(arrays[key]) for key in DIGESTS[name]} == DIGESTS[name]
    else:
        assert set(STORED[name]) == set(GOLDEN["digests"][0]["runs"][name])
        assert_within_tolerance(arrays, STORED[name])
