"""``validate`` on a case beyond the flown wheel's momentum capacity: the need against the
capacity from the momentum balance, and the named outcome in the report."""

from __future__ import annotations

import math

import pytest

from spaceslew.params import ActuatorParams, Hardware, load_spacecraft_file
from spaceslew.sim.scenario import FIG3_SETTINGS, fig6_tracking
from spaceslew.studies.validate import validate, validation_cases
from spaceslew.studies.validate_wheel import wheel_limit

EXAMPLE = "examples/hardware_example.toml"


def test_fig6_needs_more_momentum_than_the_example_wheel_holds():
    """Fig 6 ends tracking a target at 5 deg/s^2 x 40 s = 3.49 rad/s: the wheel must take
    (I + J_w)(3.49 rad/s - 2 deg/s) = 106 N*m*s (measured: the peak of a modal-rotating
    run with the wheel unlimited, 106.15 N*m*s); the example wheel holds 0.05 x 600."""
    craft, hardware = load_spacecraft_file(EXAMPLE)
    cases = {
        n: c.with_(spacecraft=craft, hardware=hardware) for n, c in validation_cases().items()
    }
    limit = wheel_limit(cases["fig6"], 40.0)
    inertia, j_w = craft.total_inertia, 0.05
    expected = (inertia + j_w) * (math.radians(5.0) * 40.0 - math.radians(2.0))
    assert limit.need == pytest.approx(expected, rel=1e-12)
    assert limit.capacity == pytest.approx(30.0)
    assert limit.reachable_rate == pytest.approx(math.radians(2.0) + 30.0 / (inertia + j_w))
    assert wheel_limit(cases["fig3"], 12.0) is None and wheel_limit(cases["fig4"], 12.0) is None
    unlimited = hardware.actuator.__class__(wheel_inertia=0.05)
    assert wheel_limit(cases["fig6"].with_(hardware=Hardware(actuator=unlimited)), 40.0) is None


def test_validate_names_the_outcome_and_compares_the_plants_until_the_wheel_saturates():
    small = Hardware(actuator=ActuatorParams(wheel_inertia=0.05, max_wheel_speed=20.0))
    case = fig6_tracking(settings=dict(FIG3_SETTINGS), duration=1.0)
    report = validate(n_segments=4, cases={"track": case}, hardware=small)
    rows = [c for c in report.checks if c.case == "track" and c.counted]
    outcome = [c for c in rows if "beyond the wheel's momentum capacity" in c.quantity]
    assert len(outcome) == 1 and outcome[0].passed, outcome
    assert "holds 1 N*m*s" in outcome[0].quantity
    angle = [c for c in rows if c.quantity.startswith("max hub-angle difference (until")]
    assert len(angle) == 1 and angle[0].passed, angle  # 0.0064 deg measured at N = 4
    whole = [c for c in report.checks if c.case == "track" and "whole run" in c.quantity]
    assert len(whole) == 1 and not whole[0].counted
