"""spaceslew compare: every law on one slew; rigid-time bound, energy ratios, CLI, Fig 4."""

import json
import math

import pytest

from spaceslew.cli import main
from spaceslew.errors import ParameterError
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.studies.compare import (
    COMPARE_FILE,
    TUNED_SMOOTH_SETTINGS,
    Entry,
    compare,
    default_entries,
    format_table,
)
from spaceslew.studies.parallel import run_parallel, simulate_metrics
from spaceslew.viz.paper_figures import FIG4_LQR_LABEL

#: Coarser control period and shorter runs than the defaults: fast, still settled.
DT = 2e-3
DURATION_S = 6.0
BASE = rest_to_rest(15.0, plant="modal", control_dt=DT, duration=DURATION_S)
ENTRIES = [
    Entry("bang-bang", "bang-bang"),
    Entry("smooth-tuned", "smooth", dict(TUNED_SMOOTH_SETTINGS)),
    Entry("zv", "zv", {"n_modes": 2}),
]


@pytest.fixture(scope="module")
def comparison():
    return compare(BASE, ENTRIES, workers=1, progress=False)


def test_no_law_settles_before_the_rigid_minimum_time(comparison):
    rows, _ = comparison
    for row in rows:
        # eq (10) bounds every rest-to-rest slew; the settling box (0.05 deg/s) lets the
        # exact bang-bang arrive at most u0/I-limited 5 ms early.
        assert row.settle_time_ratio is not None and row.settle_time_ratio > 0.99


def test_energy_ratios_are_to_bang_bang_and_smoothing_cuts_them(comparison):
    rows, results = comparison
    bang, smooth, zv = rows
    assert bang.residual_energy_ratio == pytest.approx(1.0)
    assert smooth.residual_energy_ratio < 1e-2  # "several orders of magnitude" (paper)
    # the two-mode ZV shaper leaves the hub still once its last impulse is over
    shaper_end = results[2].metadata["controller_settings"]["shaper_duration"]
    assert zv.metrics["settle_time"] <= zv.metrics["t_rigid"] + shaper_end + 0.05
    assert zv.residual_energy_ratio < 1e-2


def test_rows_have_the_documented_keys_and_the_table_every_law(comparison):
    rows, _ = comparison
    keys = {"law", "settle_time", "settle_time_ratio", "residual_elastic_energy"}
    keys |= {"residual_energy_ratio", "peak_torque", "torque_sign_changes"}
    for row, entry in zip(rows, ENTRIES, strict=True):
        assert keys <= set(row.as_dict()) and row.as_dict()["law"] == entry.label
        assert row.metrics["peak_torque"] <= BASE.spacecraft.max_torque * (1 + 1e-12)
    table = format_table(rows)
    assert all(entry.label in table for entry in ENTRIES)


def test_the_first_entry_must_be_the_bang_bang_reference():
    with pytest.raises(ParameterError, match="bang-bang"):
        compare(BASE, ENTRIES[1:], workers=1, progress=False)


def test_parallel_runs_match_serial_runs_in_order():
    scenarios = [BASE.with_(law=e.law, settings=e.settings, duration=0.3) for e in ENTRIES]
    serial = run_parallel(scenarios, simulate_metrics, workers=1, progress=False)
    parallel = run_parallel(scenarios, simulate_metrics, workers=2, progress=False)
    assert serial == parallel


def test_default_entries_are_the_issues_laws():
    labels = [e.label for e in default_entries()]
    assert labels == [
        "bang-bang",
        "smooth-fig3",
        "smooth-fig4",
        "smooth-tuned",
        "lqr-modal",
        "zv",
        "zvd",
        "time-optimal",
        "robust-time-optimal",
        "tracked-time-optimal",
        "adaptive-time-optimal",
    ]


def test_fig4_gains_the_lqr_overlay():
    from spaceslew.viz.figures import FigureOptions, figure_spec, planned_runs

    runs = planned_runs(figure_spec("fig4"), FigureOptions(plant="modal", quick=True))
    assert runs[FIG4_LQR_LABEL].law == "lqr-modal"
    assert runs[FIG4_LQR_LABEL].initial_error == pytest.approx(-math.radians(15.0))


def test_cli_prints_json_rows_and_saves_every_run(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", "--plant", "modal", "--laws", "zv", "--control-dt", str(DT)]
    args += ["--duration", "4", "--json", "--quiet", "--workers", "1", "--out", str(out)]
    assert main(args) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["law"] for r in rows] == ["bang-bang", "zv"]
    assert (out / "zv" / "result.npz").is_file() and (out / "bang-bang" / "summary.json").is_file()
    assert json.loads((out / COMPARE_FILE).read_text()) == rows


def test_cli_refuses_an_unknown_row_in_one_line(capsys):
    assert main(["compare", "--plant", "modal", "--laws", "nope", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "nope" in err and "\n" not in err
