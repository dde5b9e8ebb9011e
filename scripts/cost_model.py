"""Re-measure the constants of spaceslew/sim/cost.py and models/timestep.py on this machine.

Prints, per segment count N: the model's nv, its highest natural frequency against
``CHAIN_FREQUENCY_RATIO (N/L)^2 sqrt(EI/rho)``, the cost of one raw RK4 ``mj_step``
against the envelope ``mujoco_step_cost_s(nv)``, and a closed-loop run's wall time
against :func:`spaceslew.sim.cost.plant_cost`'s estimate (each timing: best of 3).

    python scripts/cost_model.py
"""

from __future__ import annotations

import math
import time

import mujoco

from spaceslew.control.base import Target
from spaceslew.models import mjcf
from spaceslew.models.linearize import highest_frequency
from spaceslew.models.timestep import CHAIN_FREQUENCY_RATIO
from spaceslew.params import DEFAULT_SPACECRAFT as CRAFT
from spaceslew.sim.cost import mujoco_step_cost_s, plant_cost
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import build_plant, run

DURATION_S = 2.0


def best_of(repeats: int, call) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    scale = math.sqrt(CRAFT.flexural_rigidity / CRAFT.linear_density)
    print("N    nv   omega_max/((N/L)^2 sqrt(EI/rho))   step us (envelope)   run s (estimate)")
    for n in (5, 10, 20, 40):
        model = mjcf.spacecraft_model(CRAFT, n)
        ratio = highest_frequency(model) / ((n / CRAFT.appendage_length) ** 2 * scale)
        data = mujoco.MjData(model)
        steps = 500
        step_s = best_of(3, lambda m=model, d=data, k=steps: mujoco.mj_step(m, d, nstep=k)) / steps
        scenario = rest_to_rest(15.0, plant="mujoco", n_segments=n, duration=DURATION_S)
        plant = build_plant(scenario, Target())
        estimate = plant_cost(plant, round(DURATION_S / scenario.control_dt)).wall_s
        wall = best_of(3, lambda s=scenario: run(s))
        print(
            f"{n:<4d} {model.nv:<4d} {ratio:8.4f} (constant {CHAIN_FREQUENCY_RATIO})"
            f"{step_s * 1e6:14.1f} ({mujoco_step_cost_s(model.nv) * 1e6:.1f})"
            f"{wall:12.2f} ({estimate:.2f})"
        )


if __name__ == "__main__":
    main()
