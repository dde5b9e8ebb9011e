"""The campaign's table: order statistics of every run (an unsettled run is "never"),
Wilson intervals that hold the observed fraction, the goal as ``compare`` judges it, and
the table printed at the end of ``spaceslew campaign``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from spaceslew.cli import main
from spaceslew.studies.campaign_table import (
    format_campaign_table,
    parameter_unit,
    summarise_campaign,
)
from spaceslew.studies.compare import GOAL_ENERGY_RATIO, GOAL_SETTLE_RATIO


def _runs(settle: list[float | None], energy: list[float], t_rigid: float = 2.0) -> pd.DataFrame:
    n = len(settle)
    return pd.DataFrame(
        {
            "law": ["a"] * n,
            "index": range(n),
            "status": ["ok"] * n,
            "t_rigid": [t_rigid] * n,
            "settle_time": [np.nan if s is None else s for s in settle],
            "residual_elastic_energy": energy,
        }
    )


def test_percentiles_are_runs_own_values_and_an_unsettled_run_is_never():
    settle = [2.0 + 0.02 * k for k in range(99)] + [None]  # ratios 1.00 .. 1.98, one never
    (row,) = summarise_campaign(_runs(settle, [1e-6] * 100), reference=1.0)
    assert row.runs == 100 and row.settled == 99
    median, p90, p99 = row.settle_ratio_percentiles
    assert median == pytest.approx(1.49) and p90 == pytest.approx(1.89)
    assert p99 == pytest.approx(1.98)  # the 99th of 100 runs is the slowest that settled
    (worse,) = summarise_campaign(_runs(settle[:98] + [None, None], [1e-6] * 100), 1.0)
    assert math.isinf(worse.settle_ratio_percentiles[2])
    low, high = row.settled_interval
    assert low < 0.99 < high <= 1.0


def test_the_goal_is_compares_goal_run_by_run():
    t_rigid = 2.0
    fast, slow = GOAL_SETTLE_RATIO * t_rigid * 0.99, GOAL_SETTLE_RATIO * t_rigid * 1.01
    quiet, loud = GOAL_ENERGY_RATIO * 0.5, GOAL_ENERGY_RATIO * 2.0
    runs = _runs([fast, fast, slow, None], [quiet, loud, quiet, quiet], t_rigid)
    (row,) = summarise_campaign(runs, reference=1.0)
    assert row.goal_passed == 1  # only fast and quiet
    (no_reference,) = summarise_campaign(runs, reference=None)
    assert no_reference.goal_passed is None and no_reference.median_energy_ratio is None
    assert "n/a" in format_campaign_table([no_reference], None)


def test_every_dispersible_kind_of_parameter_has_its_unit():
    assert parameter_unit("flexural_rigidity") == "N·m²"
    assert parameter_unit("sensors.attitude_noise") == "rad"
    assert parameter_unit("structure.damping_ratio") == "1"
    assert parameter_unit("initial_error") == "rad"


SPEC = """
[campaign]
samples = 4
seed = 3
plant = "modal"
law = ["smooth", "zvd"]
duration = 6.0
chunk = 2
[dispersions.flexural_rigidity]
kind = "uniform"
relative = 0.1
"""


def test_campaign_ends_with_its_table_and_resumes(tmp_path: Path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[:2] == ["law", "runs"]
    rows = {line.split()[0]: line.split() for line in lines[3:5]}
    assert set(rows) == {"smooth", "zvd"} and rows["zvd"][1] == "4"
    assert "E_bb = " in lines[-1]
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert "settle_time_vs_flexural_rigidity.png" in figures
    assert main(["campaign", str(spec), "--out", str(out), "--no-progress", "--json"]) == 0
    import json

    document = json.loads(capsys.readouterr().out)
    assert [row["law"] for row in document["table"]] == ["smooth", "zvd"]
