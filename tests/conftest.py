"""Test configuration: headless matplotlib, no telemetry."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("RERUN_TELEMETRY_ENABLED", "false")
