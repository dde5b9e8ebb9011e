"""Test configuration: headless matplotlib, no telemetry."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
# rerun 0.41: TELEMETRY_ENABLED switches its tracing off (spaceslew.viz.replay forces it too);
# its CLI's usage analytics stay off while CI is set.
os.environ["TELEMETRY_ENABLED"] = "false"
os.environ.setdefault("CI", "1")
