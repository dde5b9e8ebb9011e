"""What the adaptive law's residual elastic energy is made of, on the nominal slew.

Flies ``adaptive-time-optimal`` on the default spacecraft's 15 deg slew on the modal plant
(ideal sensors, undamped; ``--plant-modes`` modes, 12 by default: 6 more than the law
plans with) and prints, for each variant, the settle time over t_rigid and the elastic
energy at the settle instant (the ``compare`` table's residual), mode by mode:

* ``n_modes`` of the plan (3 to 6);
* the identification, or the truth as the identifier (``oracle``);
* the tracking and terminal PD on, or off (the plan flown open loop after the re-plan).

It also prints, for each plan, the energy the modes it leaves out would keep with their
phases unrelated: ``1/2 sum_{k > n} (b_k / omega_k)^2 sum_j du_j^2`` over the torque
steps ``du_j`` flown (each step rings an undamped mode ``k`` with hub-angle amplitude
``du b_k^2 / omega_k^2``), the floor of an ``n``-mode plan.

``PYTHONPATH=$PWD python scripts/adaptive_residual.py [--plant-modes 12] [--angle 15]``
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from adaptive_study import oracle_for  # noqa: E402

from spaceslew.control.adaptive import AdaptiveTimeOptimal  # noqa: E402
from spaceslew.control.base import Measurement, Target  # noqa: E402
from spaceslew.params import IDEAL_HARDWARE, SpacecraftParams  # noqa: E402
from spaceslew.reference.modal import build_modal_model  # noqa: E402
from spaceslew.sim.batch_modal import BatchModalPlant  # noqa: E402
from spaceslew.sim.results import SETTLE_ANGLE_TOL_DEG, SETTLE_RATE_TOL_DEG_S  # noqa: E402

#: J, bang-bang's residual on the same slew and plant (``spaceslew compare --plant modal``).
BANG_BANG_RESIDUAL_J = 1.36e-2
CONTROL_DT = 1e-3  # s


def fly(
    craft: SpacecraftParams, angle_deg: float, plant_modes: int, n_modes: int,
    oracle: bool, feedback: bool,
) -> dict[str, Any]:  # fmt: skip
    """One run: settle / t_rigid, each flexible mode's energy (J) at the settle instant,
    and the torque flown (N*m, one value per control period)."""
    e0 = -math.radians(angle_deg)
    identifier = oracle_for([craft], e0, 0.0, n=n_modes) if oracle else None
    law = AdaptiveTimeOptimal(craft, CONTROL_DT, identifier, n_modes=n_modes)
    if not feedback:
        law._set_gains = lambda omega_1, inertia: _no_gains(law, omega_1)  # type: ignore[method-assign]
        law._set_gains(0.0, 0.0)
    plant = BatchModalPlant(
        [craft], np.array([e0]), np.zeros(1), CONTROL_DT, n_modes=plant_modes,
        structure=replace(IDEAL_HARDWARE.structure, damping_ratio=0.0),
    )  # fmt: skip
    t_rigid = 2.0 * math.sqrt(craft.total_inertia * abs(e0) / craft.max_torque)
    angle, rate = plant.reset()
    law.plan(0.0, Measurement(angle, rate), Target())
    omega2 = plant._omega2[0]
    rows, torques = [], []
    for _ in range(int(1.3 * t_rigid / CONTROL_DT)):
        u = np.atleast_1d(law(plant.time(), Measurement(angle, rate)))
        energy = 0.5 * (plant.eta_dot[0] ** 2 + omega2 * plant.eta[0] ** 2)
        rows.append((plant.time(), angle[0], rate[0], *energy[1:]))
        torques.append(u[0])
        angle, rate = plant.step(u)
    out = np.array(rows)
    inside = (np.abs(np.degrees(out[:, 1])) <= SETTLE_ANGLE_TOL_DEG) & (
        np.abs(np.degrees(out[:, 2])) <= SETTLE_RATE_TOL_DEG_S
    )
    outside = np.flatnonzero(~inside)
    settle = outside[-1] + 1 if outside.size else 0
    return {
        "settle": out[settle, 0] / t_rigid,
        "modes": out[settle, 3:],
        "torque": np.array(torques),
    }


def _no_gains(law: AdaptiveTimeOptimal, omega_1: Any) -> None:
    law.kp = law.kd = 0.0 * np.asarray(omega_1)


def floor_j(craft: SpacecraftParams, torque: np.ndarray, n_modes: int, plant_modes: int) -> float:
    """J, the energy the modes above ``n_modes`` keep with unrelated phases."""
    model = build_modal_model(craft, n_modes=plant_modes)
    b, omega = model.modal_input[n_modes + 1 :], model.omega[n_modes + 1 :]
    steps = np.diff(np.concatenate([[0.0], torque, [0.0]]))
    return float(0.5 * np.sum((b / omega) ** 2) * np.sum(steps**2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant-modes", type=int, default=12)
    parser.add_argument("--angle", type=float, default=15.0)
    args = parser.parse_args()
    craft = SpacecraftParams()
    variants = [(3, False, True), (3, True, True), (3, False, False), (3, True, False)]
    variants += [(n, o, True) for n in (4, 5, 6) for o in (False, True)]
    print(f"{args.angle:g} deg, modal plant of {args.plant_modes} modes, ideal sensors, undamped")
    print(
        "n_modes identifier feedback  settle/t_rigid  residual J  /bang-bang  floor J  modes 1.."
    )
    for n, oracle, feedback in variants:
        run = fly(craft, args.angle, args.plant_modes, n, oracle, feedback)
        total = float(np.sum(run["modes"]))
        floor = floor_j(craft, run["torque"], n, args.plant_modes)
        modes = " ".join(f"{e:.1e}" for e in run["modes"][:8])
        print(
            f"{n:7d} {'truth' if oracle else 'fit':>10} {'on' if feedback else 'off':>8} "
            f"{run['settle']:15.4f} {total:11.2e} {total / BANG_BANG_RESIDUAL_J:11.1e} "
            f"{floor:8.1e}  {modes}",
            flush=True,
        )


if __name__ == "__main__":
    main()
