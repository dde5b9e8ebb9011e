"""The sensor-tolerance study (issue 16): its sweeps, its reading of runs, its command."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from spaceslew.errors import ParameterError
from spaceslew.studies.tolerance import (
    REFERENCE_SENSORS,
    Point,
    ToleranceStudy,
    check_sweeps,
    sensors_at,
)


def test_the_noise_sweep_scales_every_noise_and_the_delay_sweep_none() -> None:
    noisy = sensors_at(Point("law", "noise", 3.0, 2), REFERENCE_SENSORS)
    assert noisy.attitude_noise == 3.0 * REFERENCE_SENSORS.attitude_noise
    assert noisy.gyro_angle_random_walk == 3.0 * REFERENCE_SENSORS.gyro_angle_random_walk
    assert noisy.gyro_bias_instability == 3.0 * REFERENCE_SENSORS.gyro_bias_instability
    assert noisy.seed == 2 and noisy.delay_samples == 0
    late = sensors_at(Point("law", "delay", 5.0, 0), REFERENCE_SENSORS)
    assert late.delay_samples == 5 and late.sample_period == REFERENCE_SENSORS.sample_period
    assert late.attitude_noise == late.gyro_angle_random_walk == late.gyro_bias_instability == 0


def _study(settles: list[float | None]) -> ToleranceStudy:
    points = [Point("a", "noise", k, s) for k in (0.0, 1.0, 10.0) for s in (0, 1)]
    runs = [
        {"settle_time": t, "jitter_deg": 1e-3, "rate_jitter_deg_s": 1e-3, "refused": None}
        for t in settles
    ]
    return ToleranceStudy(points, runs, ["a"], 2.5, REFERENCE_SENSORS)


def test_tolerated_is_the_last_value_at_and_below_which_every_run_settled() -> None:
    assert _study([3.0, 3.1, 3.5, 4.0, None, 5.0]).tolerated("a", "noise") == 1.0
    assert _study([3.0, None, 3.5, 4.0, 5.0, 5.0]).tolerated("a", "noise") is None
    assert _study([3.0] * 6).tolerated("a", "noise") == 10.0
    # a run settling again beyond the first failure does not extend the tolerance
    assert _study([3.0, 3.0, None, 3.0, 3.0, 3.0]).tolerated("a", "noise") == 0.0
    rows = _study([3.0, 3.1, 3.5, 4.0, None, 5.0]).rows("a", "noise")
    assert [r["settle_time"] for r in rows] == [3.1, 4.0, None]
    assert [r["settled"] for r in rows] == [2, 2, 1]


@pytest.mark.parametrize(
    ("scales", "delays", "seeds"),
    [([], [0], 1), ([-1.0], [0], 1), ([math.inf], [0], 1), ([1.0], [], 1), ([1.0], [-1], 1),
     ([1.0], [0], 0)],
)  # fmt: skip
def test_bad_sweeps_are_refused(scales, delays, seeds) -> None:
    with pytest.raises(ParameterError):
        check_sweeps(scales, delays, seeds)


def test_the_command_writes_the_study_and_its_figure(tmp_path: Path) -> None:
    out = tmp_path / "tolerance"
    done = subprocess.run(
        [sys.executable, "-m", "spaceslew", "tolerance", "--noise", "0", "30", "--delays", "0",
         "20", "--seeds", "1", "--quiet", "--workers", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    document = json.loads((out / "tolerance.json").read_text())
    assert (out / "tolerance.png").stat().st_size > 10_000
    laws = document["laws"]
    assert set(laws) == {
        "smooth-fig3", "smooth-fig4", "smooth-tuned", "tracked-time-optimal",
        "adaptive-time-optimal",
    }  # fmt: skip
    for label, sweeps in laws.items():
        noiseless, loud = sweeps["noise"]["rows"]
        # noiseless sensors at 100 Hz: every law settles; 30x the reference noise shakes
        # the hub more than noiseless sensors do (the smooth law, not rest-to-rest, always
        # starts; the tracked law refuses a first gyro sample beyond the rest tolerance)
        assert noiseless["settle_time"] is not None and noiseless["refused"] == 0
        if label.startswith("smooth"):
            assert loud["refused"] == 0
        if loud["refused"] < loud["runs"]:
            assert loud["jitter_deg"] > noiseless["jitter_deg"]
        late = sweeps["delay"]["rows"]
        assert late[1]["jitter_deg"] > late[0]["jitter_deg"]  # 200 ms shakes more than 0


def test_a_control_period_the_reference_sample_period_is_no_multiple_of_is_refused() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "spaceslew", "tolerance", "--control-dt", "0.004", "--noise",
         "1", "--delays", "0", "--seeds", "1", "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "whole multiple of the control period 0.004 s" in done.stderr
