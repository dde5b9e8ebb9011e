"""SlewResult: metrics on known histories, exact save/load round trip, atomic writes."""

import json
import math

import numpy as np
import pytest

from spaceslew.errors import ParameterError
from spaceslew.sim.results import (
    RESULT_FILE,
    SERIES,
    SUMMARY_FILE,
    SlewResult,
    load_result,
    save_result,
    torque_sign_changes,
)

I_TOTAL = 30.0  # kg m^2
U0 = 5.0  # N m
ANGLE_15_DEG = math.radians(15.0)  # rad


def rigid_bang_bang(angle=ANGLE_15_DEG, dt=1e-3, tail=2.0) -> SlewResult:
    """Exact rigid-body rest-to-rest bang-bang history (e0 = -angle), then rest."""
    t_f = 2 * math.sqrt(I_TOTAL * angle / U0)
    t = np.arange(0.0, t_f + tail, dt)
    a = U0 / I_TOTAL
    half = t_f / 2
    first = t < half
    rate = np.where(first, a * t, np.maximum(a * (t_f - t), 0.0))
    e = np.where(first, -angle + 0.5 * a * t**2, -0.5 * a * np.maximum(t_f - t, 0.0) ** 2)
    torque = np.where(first, U0, np.where(t < t_f, -U0, 0.0))
    series = {name: np.zeros_like(t) for name in SERIES}
    series.update(t=t, hub_angle=e, hub_rate=rate, error=e, error_rate=rate, torque=torque)
    series["elastic_energy"] = 1e-3 * np.exp(-t)
    meta = {
        "max_torque": U0,
        "total_inertia": I_TOTAL,
        "plant": "modal",
        "law": "bang-bang",
        "n_segments": None,
        "duration": float(t[-1]),
    }
    return SlewResult(series, "eta", np.zeros((len(t), 3)), meta)


def test_settle_time_of_exact_bang_bang_is_within_a_sample_of_t_rigid():
    result = rigid_bang_bang()
    m = result.metrics()
    assert m["t_rigid"] == pytest.approx(2 * math.sqrt(I_TOTAL * math.radians(15) / U0))
    # |e| <= 0.05 deg is reached slightly before t_f: e = -(a/2)(t_f - t)^2, rate = a (t_f - t)
    a = U0 / I_TOTAL
    t_inside = m["t_rigid"] - math.radians(0.05) / a  # rate condition binds first
    assert m["settle_time"] == pytest.approx(t_inside, abs=2e-3)
    assert m["torque_sign_changes"] == 1
    assert m["peak_torque"] == U0
    assert m["residual_elastic_energy"] == pytest.approx(1e-3 * math.exp(-m["settle_time"]))


def test_never_settling_run_reports_none():
    result = rigid_bang_bang(tail=0.0)
    result.series["error"][-1] = math.radians(1.0)
    m = result.metrics()
    assert m["settle_time"] is None and m["residual_elastic_energy"] is None


def test_small_torque_chatter_is_not_counted_as_switching():
    torque = np.array([5.0, 5.0, -5.0, -5.0, 0.01, -0.01, 0.02, -0.03])
    assert torque_sign_changes(torque, 5.0) == 1


def test_save_load_round_trip_is_exact(tmp_path):
    result = rigid_bang_bang()
    save_result(result, tmp_path / "run")
    loaded = load_result(tmp_path / "run")
    for name in SERIES:
        np.testing.assert_array_equal(loaded.series[name], result.series[name])
    np.testing.assert_array_equal(loaded.coordinates, result.coordinates)
    assert loaded.coordinate_name == "eta" and loaded.metadata == result.metadata
    assert load_result(tmp_path / "run" / RESULT_FILE).metadata == result.metadata
    summary = json.loads((tmp_path / "run" / SUMMARY_FILE).read_text())
    assert summary["settle_time"] == result.metrics()["settle_time"]
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == [RESULT_FILE, SUMMARY_FILE]


def test_failed_save_leaves_nothing_behind(tmp_path, monkeypatch):
    result = rigid_bang_bang()
    result.metadata["bad"] = object()  # not serialisable: fails before any file
    with pytest.raises(TypeError):
        save_result(result, tmp_path / "run")
    assert not (tmp_path / "run").exists()

    def broken_savez(*args, **kwargs):
        raise OSError("disk full")

    result.metadata.pop("bad")
    monkeypatch.setattr(np, "savez_compressed", broken_savez)
    with pytest.raises(OSError, match="disk full"):
        save_result(result, tmp_path / "run")
    assert list((tmp_path / "run").iterdir()) == []  # no result, no summary, no temporaries


def test_inconsistent_lengths_and_missing_files_are_refused(tmp_path):
    result = rigid_bang_bang()
    series = dict(result.series)
    series["torque"] = series["torque"][:-1]
    with pytest.raises(ParameterError, match="lengths"):
        SlewResult(series, "eta", result.coordinates, result.metadata)
    with pytest.raises(ParameterError, match="no saved result"):
        load_result(tmp_path / "missing")
