"""Robustness study: dispersed plants, nominal designs; open loop fails where feedback holds."""

import json
import math
from dataclasses import replace

import pytest

from spaceslew.cli import main
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import FIG4_SETTINGS, rest_to_rest
from spaceslew.studies.compare import Entry
from spaceslew.studies.robustness import (
    DISPERSION,
    grid_plants,
    monte_carlo_plants,
    order_statistic,
    study,
)

DT = 2e-3


def _factor(plant, name):
    return getattr(plant, name) / getattr(DEFAULT_SPACECRAFT, name)


def test_monte_carlo_plants_are_seeded_and_inside_the_dispersion():
    plants = monte_carlo_plants(DEFAULT_SPACECRAFT, 50, seed=3)
    assert plants == monte_carlo_plants(DEFAULT_SPACECRAFT, 50, seed=3)
    assert plants != monte_carlo_plants(DEFAULT_SPACECRAFT, 50, seed=4)
    for name, d in DISPERSION.items():
        factors = [_factor(p, name) for p in plants]
        assert all(1 - d <= f <= 1 + d for f in factors)
        assert max(factors) - min(factors) > d  # spread over the range, not one value
    assert {p.appendage_length for p in plants} == {DEFAULT_SPACECRAFT.appendage_length}


def test_the_grid_holds_the_nominal_plant_and_every_corner():
    plants = grid_plants(DEFAULT_SPACECRAFT)
    assert len(plants) == 27 and DEFAULT_SPACECRAFT in plants
    stiff_light = replace(
        DEFAULT_SPACECRAFT,
        flexural_rigidity=DEFAULT_SPACECRAFT.flexural_rigidity * 1.2,
        hub_inertia=DEFAULT_SPACECRAFT.hub_inertia * 0.9,
        linear_density=DEFAULT_SPACECRAFT.linear_density * 0.9,
    )
    assert any(
        all(
            math.isclose(a, b)
            for a, b in zip(p.to_dict().values(), stiff_light.to_dict().values(), strict=True)
        )
        for p in plants
    )


def test_order_statistics_keep_never_settled_runs_infinite():
    values = [3.0, 1.0, math.inf, 2.0]
    assert order_statistic(values, 0.5) == 2.0
    assert order_statistic(values, 0.9) == math.inf == order_statistic(values, 1.0)


def test_open_loop_shaping_misses_a_heavier_hub_that_feedback_still_settles():
    heavier = replace(DEFAULT_SPACECRAFT, hub_inertia=1.1 * DEFAULT_SPACECRAFT.hub_inertia)
    entries = [
        Entry("smooth-fig4", "smooth", dict(FIG4_SETTINGS)),
        Entry("zv", "zv", {"n_modes": 2}),
    ]
    base = rest_to_rest(15.0, plant="modal", control_dt=DT, duration=9.0)
    result = study(base, [heavier], entries, workers=1, progress=False)
    smooth, zv = result.samples
    assert smooth.settle_time < 9.0  # the closed loop corrects the inertia error
    # open loop: the nominal profile's net impulse is zero, so the hub stops, but short
    # of the target by (1 - I_nominal / I_true) of the slew (rigid body, eq 6)
    assert zv.settle_time == math.inf
    shortfall = 15.0 * (1 - DEFAULT_SPACECRAFT.total_inertia / heavier.total_inertia)
    assert zv.metrics["final_error_deg"] == pytest.approx(-shortfall, rel=0.05)
    summary = result.summary()
    assert summary["zv"]["never_settled"] == 1 and summary["smooth-fig4"]["never_settled"] == 0


def test_cli_reports_the_distribution_as_json(capsys):
    args = ["robustness", "--samples", "2", "--laws", "smooth-tuned", "--control-dt", str(DT)]
    assert main([*args, "--json", "--quiet"]) == 0
    document = json.loads(capsys.readouterr().out)
    summary = document["summary"]["smooth-tuned"]
    assert summary["runs"] == 2 and len(document["samples"]) == 2
    assert set(summary["settle_time"]) == {"median", "p90", "max"}
    t_rigid = [s["metrics"]["t_rigid"] for s in document["samples"]]
    assert t_rigid[0] != pytest.approx(t_rigid[1])  # each plant's own rigid time


def test_monte_carlo_is_the_equivalent_campaign(tmp_path, capsys):
    """``robustness --samples N --out`` writes the runs.parquet of the campaign spec with
    the same laws, settings and uniform dispersions (same draws, same engine), and its
    summary is drawn from those rows."""
    import pandas as pd

    from spaceslew.cli.robustness import CAMPAIGN_FILES
    from spaceslew.studies.campaign import run_campaign
    from spaceslew.studies.campaign_spec import load_spec
    from spaceslew.studies.robustness import CAMPAIGN_OUTPUTS

    assert CAMPAIGN_FILES == CAMPAIGN_OUTPUTS
    laws = ["smooth-fig4", "zv"]
    args = ["robustness", "--samples", "2", "--seed", "5", "--laws", *laws]
    args += ["--control-dt", str(DT), "--quiet", "--json", "--out", str(tmp_path / "rob")]
    assert main(args) == 0
    document = json.loads(capsys.readouterr().out)
    settings = "\n".join(f"{k} = {json.dumps(v)}" for k, v in FIG4_SETTINGS.items())
    dispersions = "".join(
        f'[dispersions.{name}]\nkind = "uniform"\nrelative = {d!r}\n'
        for name, d in DISPERSION.items()
    )
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[campaign]\nsamples = 2\nseed = 5\nplant = "modal"\nlaw = ["smooth", "zv"]\n'
        f"angle_deg = 15.0\ncontrol_dt = {DT!r}\n[settings]\n{settings}\nn_modes = 2\n"
        + dispersions
    )
    run_campaign(load_spec(spec), tmp_path / "mc", progress=False)  # what `campaign` runs
    ours = pd.read_parquet(tmp_path / "rob" / "runs.parquet")
    theirs = pd.read_parquet(tmp_path / "mc" / "runs.parquet")
    pd.testing.assert_frame_equal(ours, theirs, check_exact=True)
    assert (tmp_path / "rob" / "figures").is_dir() and (tmp_path / "rob" / "robustness.json")
    smooth = theirs[theirs["law"] == "smooth"]
    drawn = [s["metrics"]["settle_time"] for s in document["samples"][:2]]
    assert drawn == [None if math.isnan(t) else t for t in smooth["settle_time"]]
    factors = [s["plant"]["hub_inertia"] for s in document["samples"][:2]]
    assert factors == list(smooth["hub_inertia"])
