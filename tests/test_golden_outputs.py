"""Golden outputs: the package reorganisation changed no number.

``tests/golden/layout_move.json`` holds the SHA-256 digests of every array of the three
runs of :mod:`layout_move_runs`, made with the CLI before the move, and their summary
metrics, for each numerical stack they were made on (:mod:`golden_check`). On such a
stack today's library must give the same bytes. On any other stack (another BLAS kernel
or thread count, other versions) every series must stay within :data:`golden_check.RTOL`
of the arrays stored in ``layout_move.npz`` (the same runs, bit-identical there to the
CLI before the move). The bang-bang run is compared up to its first torque reversal: from
there the law chatters on a switching function that is zero to rounding, so its switching
pattern follows the last bits of the state and another kernel's run departs by full
torque steps (its angle stays within 2e-5 of the peak); the digests check the rest.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from golden_check import (
    GOLDEN_DIR,
    assert_within_tolerance,
    current_stack,
    deviations,
    digest,
    digests_for,
    stored_arrays,
    worst_deviation,
)
from layout_move_runs import ADDED_SERIES, SCENARIOS, arrays_and_summary

from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

GOLDEN = json.loads((GOLDEN_DIR / "layout_move.json").read_text())
STORED = stored_arrays("layout_move")


def _same(value: Any, golden: Any) -> bool:
    nan = isinstance(golden, float) and math.isnan(golden) and math.isnan(value)
    return value == golden or nan


def _assert_summary(summary: dict[str, Any], golden: dict[str, Any], exact: bool) -> None:
    for key, value in golden.items():
        if isinstance(value, float) and not exact:
            assert worst_deviation(np.array(summary[key]), np.array(value)) <= 1.0, key
        else:
            assert _same(summary[key], value), (key, value, summary[key])


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_run_is_the_run_before_the_move(name: str) -> None:
    arrays, summary = arrays_and_summary(SCENARIOS[name]())
    # With the ideal actuator the command is the applied torque; with ideal sensors the
    # law saw the truth.
    for measured, truth in (("measured_angle", "hub_angle"), ("measured_rate", "hub_rate")):
        assert np.array_equal(arrays[measured], arrays[truth])
    # A law without an estimator records what it read as its estimate.
    for estimated, truth in (("estimated_angle", "hub_angle"), ("estimated_rate", "hub_rate")):
        assert np.array_equal(arrays[estimated], arrays[truth])
    assert np.array_equal(arrays["torque_command"], arrays["torque"])
    before = {key: value for key, value in arrays.items() if key not in ADDED_SERIES}
    golden = digests_for(GOLDEN, current_stack())
    if golden is not None:
        assert {key: digest(value) for key, value in before.items()} == golden[name]["arrays"]
        _assert_summary(summary, golden[name]["summary"], exact=True)
    else:
        assert set(STORED[name]) == set(before)
        assert_within_tolerance(before, STORED[name])
        _assert_summary(summary, GOLDEN["arrays"]["summary"][name], exact=False)


def _smooth_with_t1(t1_s: float, **kwargs: Any) -> dict[str, np.ndarray]:
    scenario = rest_to_rest(15.0, plant="modal", settings=dict(FIG3_SETTINGS, T1=t1_s), **kwargs)
    return arrays_and_summary(run(scenario))[0]


def test_one_ulp_in_a_gain_changes_the_bytes() -> None:
    """The digests catch the smallest change of a law's gain: T1 one ulp up (3 s run)."""
    nominal = _smooth_with_t1(FIG3_SETTINGS["T1"], duration=3.0)
    bumped = _smooth_with_t1(float(np.nextafter(FIG3_SETTINGS["T1"], math.inf)), duration=3.0)
    assert digest(bumped["torque"]) != digest(nominal["torque"])


def test_tolerance_catches_a_gain_change_of_2e_9() -> None:
    """The tolerant comparison catches T1 changed by 2e-9 (relative) on any stack: the
    torque moves by 1.36 times that, against a tolerance of 1e-9 of its peak and a
    cross-kernel spread of at most 1.4e-12 of it (1e-9 is caught by 1.36x, 5e-10 not)."""
    bumped = _smooth_with_t1(FIG3_SETTINGS["T1"] * (1.0 + 2e-9))
    assert max(deviations(bumped, STORED["sm_modal"]).values()) > 2.0
