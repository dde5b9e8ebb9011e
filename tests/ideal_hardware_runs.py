"""The runs whose bytes ``tests/golden/ideal_hardware.json`` holds (the ideal hardware
leaves every result bit-identical).

Each is a short run of one law on one plant, single-run or batched. The MuJoCo runs use
a spacecraft no other test builds (hub inertia 10.5 kg*m^2, 6 segments) and one BLAS
thread, so the per-hinge spring fit (whose last digits depend on the BLAS thread count)
is computed here, the same way as when the digests were made.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.batched import batch_metrics

#: The MuJoCo runs' spacecraft (built nowhere else in the suite).
GOLDEN_CRAFT = replace(DEFAULT_SPACECRAFT, hub_inertia=10.5)
GOLDEN_SEGMENTS = 6
_SHORT_S = 3.0


def _scenario(law: str, plant: str, **kwargs: Any) -> Any:
    settings = dict(FIG3_SETTINGS) if law == "smooth" else {}
    common = {"plant": plant, "law": law, "settings": settings, "duration": _SHORT_S}
    if plant == "mujoco":
        common |= {"spacecraft": GOLDEN_CRAFT, "n_segments": GOLDEN_SEGMENTS}
    return rest_to_rest(15.0, **(common | kwargs))


def _single(law: str, plant: str) -> Callable[..., dict[str, np.ndarray]]:
    def arrays(**kwargs: Any) -> dict[str, np.ndarray]:
        with threadpool_limits(1):
            result = run(_scenario(law, plant, **kwargs))
        return {**result.series, result.coordinate_name: result.coordinates}

    return arrays


def _batched(law: str, plant: str) -> Callable[..., dict[str, np.ndarray]]:
    def arrays(**kwargs: Any) -> dict[str, np.ndarray]:
        base = _scenario(law, plant, **kwargs)
        scenarios = [
            base.with_(initial_error=-math.radians(angle_deg)) for angle_deg in (5.0, 15.0, 30.0)
        ]
        with threadpool_limits(1):
            rows = batch_metrics(scenarios)
        return {
            name: np.array([math.nan if row[name] is None else row[name] for row in rows])
            for name in rows[0]
        }

    return arrays


#: name -> a function of Scenario overrides (e.g. ``hardware=...``) giving named arrays.
RUNS: dict[str, Callable[..., dict[str, np.ndarray]]] = {
    "bang-bang/modal": _single("bang-bang", "modal"),
    "smooth/modal": _single("smooth", "modal"),
    "smooth/modal-rk4": lambda **kw: _single("smooth", "modal")(modal_method="rk4", **kw),
    "tracked-time-optimal/modal": _single("tracked-time-optimal", "modal"),
    "smooth/mujoco": _single("smooth", "mujoco"),
    "zvd/mujoco": _single("zvd", "mujoco"),
    "smooth/modal/batch": _batched("smooth", "modal"),
    "smooth/mujoco/batch": _batched("smooth", "mujoco"),
}
