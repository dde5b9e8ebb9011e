"""A Monte Carlo campaign from Python: a spec, its runs, the table per law.

    python examples/campaign_api.py [OUT_DIR]

The spec is the TOML document of ``spaceslew campaign`` as a dict
(spaceslew/studies/campaign_spec.py); the rows are ``OUT_DIR/runs.parquet``.
"""

import sys
import tempfile
from pathlib import Path

import pandas as pd

from spaceslew.studies.campaign import RUNS_FILE, campaign_duration, run_campaign
from spaceslew.studies.campaign_spec import spec_from_document
from spaceslew.studies.campaign_table import campaign_table

spec = spec_from_document(
    {
        "campaign": {"samples": 16, "seed": 7, "plant": "modal", "law": ["smooth", "zvd"]},
        "spacecraft": {"hub_inertia": 10.0},
        "dispersions": {"flexural_rigidity": {"kind": "uniform", "relative": 0.2}},
    }
)
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "campaign"
run_campaign(spec, out, progress=False)
runs = pd.read_parquet(out / RUNS_FILE)  # one row per (law, run): draws and metrics
table, rows = campaign_table(spec, runs, campaign_duration(spec))
print(table)
print(f"{out}: {len(runs)} runs; figures in {out / 'figures'}")
