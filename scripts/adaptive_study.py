"""The adaptive law on the dispersion box's corners, step by step (docs/adaptive.md).

Runs the 8 corners (EI +-20 %, hub inertia +-10 %, linear density +-10 %) of a spacecraft
on the batched modal plant and prints each run's settle time over its own t_rigid:

* ``oracle``: the law with perfect knowledge (the identifier returns each corner's true
  model and state): what the re-plan and the tracking alone give;
* ``identify``: the law as registered (in-flight identification).

``python scripts/adaptive_study.py [--angle DEG] [--variant oracle|identify] [--sensors
ideal|reference] [--zeta Z] [--tip-mass KG] [--delay STEPS] [--robust]``
"""

from __future__ import annotations

import argparse
import itertools
import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from spaceslew.control.adaptive import AdaptiveTimeOptimal
from spaceslew.control.base import Target
from spaceslew.control.design_estimator import design_estimator
from spaceslew.control.held_response import unit_response
from spaceslew.params import IDEAL_HARDWARE, SpacecraftParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_modal import BatchModalPlant
from spaceslew.studies.tolerance import REFERENCE_SENSORS

BOX = {"flexural_rigidity": 0.2, "hub_inertia": 0.1, "linear_density": 0.1}


def corners(nominal: SpacecraftParams) -> list[SpacecraftParams]:
    """The 8 corners of the box about ``nominal``."""
    out = []
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        pairs = zip(BOX.items(), signs, strict=True)
        changes = {k: getattr(nominal, k) * (1.0 + s * d) for (k, d), s in pairs}
        out.append(replace(nominal, **changes))
    return out


@dataclass(frozen=True)
class Oracle:
    """An identification that returns the truth (each run's model and damping)."""

    omega: np.ndarray
    gain: np.ndarray
    zeta: np.ndarray
    offset: np.ndarray

    @property
    def accepted(self) -> np.ndarray:
        return np.ones(self.omega.shape[0], dtype=bool)

    def modal(self, n_modes: int) -> tuple[Any, Any, Any]:
        return self.omega[:, : n_modes + 1], self.gain[:, : n_modes + 1], self.zeta[:, :n_modes]

    def rows(self, rows: Any) -> Oracle:
        return Oracle(self.omega[rows], self.gain[rows], self.zeta[rows], self.offset[rows])

    def modal_state(self, t: float, torque: Any, control_dt: float, n_modes: int) -> Any:
        omega, gain, zeta = self.modal(n_modes)
        ratios = np.concatenate([np.zeros((omega.shape[0], 1)), zeta], axis=1)
        x, v = unit_response(omega, ratios, np.asarray(torque), control_dt, np.array([t]))
        eta, eta_dot = gain * x[:, 0], gain * v[:, 0]
        eta[:, 0] += self.offset / gain[:, 0]
        return eta, eta_dot


def oracle_for(crafts: list[SpacecraftParams], e0: float, zeta: float, n: int = 3) -> Any:
    models = [build_modal_model(c) for c in crafts]
    omega = np.array([m.omega[: n + 1] for m in models])
    gain = np.array([m.modal_input[: n + 1] for m in models])
    z = np.full((len(crafts), n), zeta)
    oracle = Oracle(omega, gain, z, np.full(len(crafts), e0))
    return lambda t, angle, torque, dt, sigma, rows: oracle.rows(rows)


def run_corners(
    nominal: SpacecraftParams, angle_deg: float, variant: str, sensors: str, zeta: float,
    settings: dict[str, Any], control_dt: float = 1e-3, seed: int = 0,
) -> tuple[np.ndarray, AdaptiveTimeOptimal, float]:  # fmt: skip
    """Each corner's settle time / its t_rigid, the law, and the wall time (s)."""
    crafts = corners(nominal)
    e0 = -math.radians(angle_deg)
    identifier = oracle_for(crafts, e0, zeta) if variant == "oracle" else None
    law = AdaptiveTimeOptimal(nominal, control_dt, identifier, **settings)
    reference = replace(REFERENCE_SENSORS, delay_samples=1, seed=seed)  # one sample late
    flown = IDEAL_HARDWARE.sensors if sensors == "ideal" else reference
    structure = replace(IDEAL_HARDWARE.structure, damping_ratio=zeta)
    if sensors != "ideal":
        law.attach_estimator(design_estimator(nominal, flown, control_dt))
    n = len(crafts)
    plant = BatchModalPlant(
        crafts, np.full(n, e0), np.zeros(n), control_dt, structure=structure, sensors=flown
    )
    t_rigid = 2.0 * math.sqrt(nominal.total_inertia * abs(e0) / nominal.max_torque)
    start = time.perf_counter()
    outcome = run_batch(
        plant, law, Target(), 3.0 * t_rigid + 3.0, nominal.max_torque,
        np.array([c.total_inertia for c in crafts]),
    )  # fmt: skip
    wall = time.perf_counter() - start
    settle = outcome.metrics["settle_time"] / outcome.metrics["t_rigid"]
    return np.where(np.isnan(settle), np.inf, settle), law, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--angle", type=float, default=15.0)
    parser.add_argument("--variant", choices=("oracle", "identify"), default="identify")
    parser.add_argument("--sensors", choices=("ideal", "reference"), default="ideal")
    parser.add_argument("--zeta", type=float, default=0.0)
    parser.add_argument("--tip-mass", type=float, default=None)
    parser.add_argument("--delay", type=int, default=1)
    parser.add_argument("--robust", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    nominal = SpacecraftParams()
    if args.tip_mass is not None:
        nominal = replace(
            nominal, tip_mass=args.tip_mass, hub_inertia=1.5 * nominal.hub_inertia,
            appendage_length=1.2 * nominal.appendage_length,
        )  # fmt: skip
    settings = {"plan_delay_steps": args.delay, "robust": args.robust}
    ratios, law, wall = run_corners(
        nominal, args.angle, args.variant, args.sensors, args.zeta, settings, seed=args.seed
    )
    print(
        f"{args.variant} {args.angle:g} deg sensors={args.sensors} zeta={args.zeta} "
        f"tip={args.tip_mass} delay={args.delay} robust={args.robust}: "
        f"settle/t_rigid {np.round(ratios, 4).tolist()} max {np.max(ratios):.4f}; "
        f"id fallbacks {law.identification_fallbacks}, replan fallbacks "
        f"{law.replan_fallbacks}, replan refusals {law.replan_refusals}; wall {wall:.1f} s"
    )


if __name__ == "__main__":
    main()
