"""The smooth-law tuner: tanh units are a reparametrisation, unstable settings are refused,
the winner honours the energy bound, and its TOML drives `spaceslew slew`."""

import json
import math

import numpy as np
import pytest

from spaceslew.cli import main
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.tune import (
    WIDTH_RANGE,
    SearchSpace,
    equivalent_settings,
    evaluate,
    max_stable_step,
    tune,
)

DT = 2e-3
BASE = rest_to_rest(15.0, plant="modal", control_dt=DT, duration=6.0)
DEG_FIG3 = {**FIG3_SETTINGS, "tanh_unit": "deg"}


def test_a_deg_setting_and_its_rad_equivalent_are_the_same_law():
    rad = equivalent_settings(DEG_FIG3, "rad")
    assert rad["alpha"] == pytest.approx(1 - 0.07 * math.pi / 180)
    assert equivalent_settings(rad, "deg") == pytest.approx(DEG_FIG3)
    short = BASE.with_(duration=1.5, allow_unstable=True)  # the same chatter, both units
    u_deg = run(short.with_(settings=DEG_FIG3)).torque
    u_rad = run(short.with_(settings=rad)).torque
    np.testing.assert_allclose(u_rad, u_deg, rtol=0, atol=1e-9 * BASE.spacecraft.max_torque)
    assert max_stable_step(BASE, rad) == pytest.approx(max_stable_step(BASE, DEG_FIG3))
    assert equivalent_settings(dict(FIG3_SETTINGS), "deg") is None  # width 0.07 k > 1


def test_a_setting_unstable_at_the_control_period_is_refused_without_a_run():
    candidate = evaluate(BASE, DEG_FIG3, "sample")  # max stable step 60 us < 2 ms
    assert candidate.max_stable_step < DT and candidate.metrics is None
    assert candidate.objective(1e-5, 10.0) == math.inf and not candidate.feasible(1.0)


def test_the_search_box_corners_are_its_bounds():
    space = SearchSpace(peak_rate=0.2)
    low, high = space.settings([0, 0, 0, 0]), space.settings([1, 1, 1, 1])
    assert 1 - low["alpha"] == pytest.approx(WIDTH_RANGE[0]) and low["T1"] == 0.0
    assert 1 - high["beta"] == pytest.approx(WIDTH_RANGE[1]) and high["phi"] == 0.1
    middle = space.settings([0.5, 0.5, 0.5, 0.5])  # log-uniform widths: geometric mean
    assert 1 - middle["alpha"] == pytest.approx(math.sqrt(WIDTH_RANGE[0] * WIDTH_RANGE[1]), 1e-3)


def test_a_small_search_returns_a_winner_within_the_energy_bound():
    # A loose bound (0.1 of bang-bang's residual energy) and a run long enough to settle,
    # so the small search has feasible candidates and the winner's choice is tested.
    base = BASE.with_(duration=10.0)
    result = tune(base, 0.1, samples=4, starts=1, max_evals=3, confirm_plant=None, progress=False)
    winner = result.winner
    assert result.bound == pytest.approx(0.1 * result.reference["residual_elastic_energy"])
    assert len(result.candidates) >= 5  # 4 samples + the refinement's new points
    feasible = [c for c in result.candidates if c.feasible(result.bound)]
    assert feasible, [c.settle_time for c in result.candidates]
    assert winner.feasible(result.bound)
    assert winner.settle_time == min(c.settle_time for c in feasible)
    assert winner.settle_time > 0.99 * winner.metrics["t_rigid"]  # no law beats eq (10)


def test_cli_writes_settings_that_slew_reads(tmp_path, capsys):
    toml = tmp_path / "tuned.toml"
    args = ["tune", "--samples", "2", "--starts", "0", "--confirm-plant", "none"]
    args += ["--control-dt", str(DT), "--workers", "1", "--quiet", "--out", str(toml)]
    assert main(args) == 0
    assert "written to" in capsys.readouterr().out
    settings = load_settings(toml, "smooth")
    assert set(settings) == {"T1", "alpha", "beta", "phi", "tanh_unit"}
    out = tmp_path / "run"
    slew_args = ["slew", "--plant", "modal", "--law", "smooth", "--settings", str(toml)]
    assert main([*slew_args, "--duration", "0.2", "--out", str(out), "--json"]) == 0
    used = json.loads((out / "summary.json").read_text())["metadata"]["controller_settings"]
    assert {k: used[k] for k in settings} == settings
