"""``validate`` under noisy sensors: both plants fly the same seeded noise over K seeds,
and the energy is judged against the spread the noise itself gives across seeds.

The criterion must pass when the plants agree and fail when they truly differ: checked
on the modal plants (cheap), where the linear and the rotating model agree to 3 % and
0.002 deg on Fig 3, and a structure damped 4 x more on mode 1 is a true difference. The
shipped example hardware (docs/hardware.md) is flown on MuJoCo at N = 14 for Figs 3 and 4.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from spaceslew.params import StructureParams
from spaceslew.params.hardware import load_spacecraft_file
from spaceslew.sim.simulate import run
from spaceslew.studies.validate import (
    Thresholds,
    compare_seeded,
    format_report,
    validate,
    validation_cases,
)
from spaceslew.studies.validate_noise import is_noisy, seeded_hardware

EXAMPLE = Path(__file__).parents[1] / "examples" / "hardware_example.toml"
SPACECRAFT, HARDWARE = load_spacecraft_file(EXAMPLE)


def _runs(plant: str, hardware, seeds: int, duration_s: float) -> list:
    base = validation_cases(duration_s)["fig3"].with_(spacecraft=SPACECRAFT, plant=plant)
    return [run(base.with_(hardware=h)) for h in seeded_hardware(hardware, seeds)]


def test_the_noise_criterion_passes_agreeing_plants_and_fails_differing_ones() -> None:
    seeds, duration_s = 3, 6.0
    assert is_noisy(HARDWARE)
    rotating = _runs("modal-rotating", HARDWARE, seeds, duration_s)
    linear = _runs("modal", HARDWARE, seeds, duration_s)
    agree = compare_seeded("fig3", rotating, linear, Thresholds())
    assert all(check.passed for check in agree), agree
    stiffer_damping = dataclasses.replace(
        HARDWARE, structure=StructureParams(damping_ratio=(0.02,))
    )
    differ = compare_seeded(
        "fig3", _runs("modal", stiffer_damping, seeds, duration_s), linear, Thresholds()
    )
    energy = [c for c in differ if c.quantity.startswith("elastic-energy")]
    assert len(energy) == 1 and not energy[0].passed, differ


def test_validate_names_the_hardware_it_flew_and_its_seeds() -> None:
    cases = {"fig4": validation_cases(0.3)["fig4"]}
    report = validate(
        SPACECRAFT, 3, cases=cases, hardware=HARDWARE, seeds=2, spacecraft_file=str(EXAMPLE)
    )
    assert report.seeds == [0, 1] and report.hardware == HARDWARE.to_dict()
    text = format_report(report)
    assert f"Hardware flown ({EXAMPLE}): [structure] damping_ratio 0.005" in text
    assert "sensor seeds 0-1" in text and "2 seeds" in text
    document = report.to_dict()
    assert document["spacecraft_file"] == str(EXAMPLE) and document["seeds"] == [0, 1]


def test_noise_free_hardware_flies_one_seed_and_the_usual_checks() -> None:
    quiet = dataclasses.replace(
        HARDWARE,
        sensors=dataclasses.replace(
            HARDWARE.sensors,
            attitude_noise=0.0,
            gyro_angle_random_walk=0.0,
            gyro_bias_instability=0.0,
        ),
    )
    report = validate(SPACECRAFT, 3, cases={"fig4": validation_cases(0.3)["fig4"]}, hardware=quiet)
    assert report.seeds == [0]
    assert "elastic-energy relative difference" in [c.quantity for c in report.checks]


@pytest.mark.parametrize("case", ["fig3", "fig4"])
def test_the_example_hardware_passes_validate_at_n_14(case: str) -> None:
    """docs/hardware.md's full example, two seeds: hub angle within 0.01 deg, energy
    within its bound, settle times agreeing (both plants settle, or neither)."""
    report = validate(
        SPACECRAFT, 14, cases={case: validation_cases()[case]}, hardware=HARDWARE, seeds=2
    )
    counted = [c for c in report.checks if c.counted and c.case == case]
    assert len(counted) == 3 and all(c.passed for c in counted), format_report(report)
