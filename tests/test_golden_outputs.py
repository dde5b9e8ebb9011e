"""Golden outputs: the package reorganisation changed no number.

``tests/golden/layout_move.json`` holds SHA-256 digests of every array of three runs
made with the CLI before the move (bang-bang and the Fig 3 smooth law, 15 deg on the
modal plant; the synchronised R2P2 slew on the rigid two-body plant) and their summary
metrics. The same scenarios run through today's library must give the same bytes.
Bit-identity is a property of one numerical stack: with other numpy or scipy versions
(other BLAS kernels) the test is skipped rather than loosened.
"""

from __future__ import annotations

import hashlib
import json
import math
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import run as run_r2p2
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

GOLDEN = json.loads((Path(__file__).parent / "golden" / "layout_move.json").read_text())

SCENARIOS = {
    "bb_modal": lambda: run(rest_to_rest(15.0, plant="modal", law="bang-bang", settings={})),
    "sm_modal": lambda: run(rest_to_rest(15.0, plant="modal", settings=dict(FIG3_SETTINGS))),
    "r2p2_sync_rigid": lambda: run_r2p2(R2P2Scenario(plant="rigid")),
}


def _same_stack() -> bool:
    return all(metadata.version(dist) == v for dist, v in GOLDEN["versions"].items())


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


@pytest.mark.skipif(not _same_stack(), reason=f"golden digests made with {GOLDEN['versions']}")
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_run_is_bit_identical_to_before_the_move(name: str) -> None:
    result = SCENARIOS[name]()
    golden = GOLDEN["runs"][name]
    arrays = {**result.series, result.coordinate_name: result.coordinates}
    digests = {k: _digest(v) for k, v in arrays.items()}
    # Series added since the digests were made (issue 16) are checked apart: with the
    # ideal actuator the command is the applied torque; with ideal sensors the law saw
    # the truth.
    for measured, truth in (("measured_angle", "hub_angle"), ("measured_rate", "hub_rate")):
        assert digests.pop(measured) == digests[truth]
    # A law without an estimator records what it read as its estimate.
    for estimated, truth in (("estimated_angle", "hub_angle"), ("estimated_rate", "hub_rate")):
        assert digests.pop(estimated) == digests[truth]
    assert np.array_equal(arrays["torque_command"], arrays["torque"])
    digests.pop("torque_command"), digests.pop("wheel_speed")
    assert digests == golden["arrays"]
    summary = result.summary()
    summary.pop("metadata")
    for key, value in golden["summary"].items():
        same = value == summary[key] or (
            isinstance(value, float) and math.isnan(value) and math.isnan(summary[key])
        )
        assert same, (key, value, summary[key])
