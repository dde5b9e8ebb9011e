"""Per-step wall time of each planned law's batch controller, ms per control step.

``python scripts/batch_law_step_cost.py [NSIM]`` (default 50): the time-optimal, robust,
tracked and LQR laws built for NSIM runs of the default spacecraft, every run starting
15 deg from a fixed target at rest (one plan), then called for 300 control steps of 1 ms
with the same measurement; one BLAS thread. Prints the law, the controller's class (a
``LoopedBatch`` is one scalar controller per run) and the mean time per step.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.params import DEFAULT_SPACECRAFT

LAWS = ("time-optimal", "robust-time-optimal", "tracked-time-optimal", "lqr-modal")
STEPS = 300
DT_S = 1e-3


def _measurement(law: str, nsim: int) -> Measurement:
    e0 = np.full(nsim, -math.radians(15.0))
    if law != "lqr-modal":
        return Measurement(e0, np.zeros(nsim))
    root = math.sqrt(DEFAULT_SPACECRAFT.total_inertia)  # rigid mode: eta_1 = sqrt(I) theta
    zeros = np.zeros(nsim)
    return ModalMeasurement(e0, zeros, np.column_stack([root * e0, zeros]), np.zeros((nsim, 2)))


def main(nsim: int) -> None:
    with threadpool_limits(1):
        for law in LAWS:
            batch = build_batch_controller(law, [DEFAULT_SPACECRAFT] * nsim, [{}] * nsim, DT_S)
            measurement = _measurement(law, nsim)
            batch.plan(0.0, measurement, Target())
            start = time.perf_counter()
            for k in range(STEPS):
                batch(k * DT_S, measurement)
            per_step_ms = (time.perf_counter() - start) / STEPS * 1e3
            print(f"{law:22s} nsim {nsim}: {per_step_ms:7.3f} ms/step  {type(batch).__name__}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
