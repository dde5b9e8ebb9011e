"""The runs whose bytes ``tests/golden/layout_move.json`` holds: the CLI's bang-bang and
Fig 3 smooth slews (15 deg, modal plant) and the synchronised R2P2 slew (rigid plant),
run before the package's layered move (commit b48a98b).

Each run gives its arrays as they were then (the series added since, measured_*,
torque_command and wheel_speed, are checked against the truth by the test) and its
summary metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import run as run_r2p2
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

#: Series added after the digests were made.
ADDED_SERIES = (
    "measured_angle",
    "measured_rate",
    "estimated_angle",
    "estimated_rate",
    "torque_command",
    "wheel_speed",
)

SCENARIOS: dict[str, Callable[[], Any]] = {
    "bb_modal": lambda: run(rest_to_rest(15.0, plant="modal", law="bang-bang", settings={})),
    "sm_modal": lambda: run(rest_to_rest(15.0, plant="modal", settings=dict(FIG3_SETTINGS))),
    "r2p2_sync_rigid": lambda: run_r2p2(R2P2Scenario(plant="rigid")),
}


def arrays_and_summary(result: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Every array of ``result`` (series and coordinates) and its summary without the
    metadata."""
    arrays = {**result.series, result.coordinate_name: result.coordinates}
    summary = result.summary()
    summary.pop("metadata")
    return arrays, summary
