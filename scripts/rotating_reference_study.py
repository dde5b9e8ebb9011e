"""MuJoCo versus the linear and the rotating modal reference on the validation cases.

For each case of :func:`spaceslew.studies.validate.validation_cases` (Fig 3, Fig 4, Fig 6) the
same scenario runs on MuJoCo (default segment count), on the linear modal reference and
on :class:`spaceslew.sim.plants.RotatingReferencePlant`; printed are the checks of
:func:`spaceslew.studies.validate.compare_runs` (largest hub-angle difference, largest
elastic-energy relative difference where the reference holds more than
``ENERGY_FLOOR_J``, settle-time difference) of MuJoCo against each reference. For the
rotating reference the energy is compared twice: its own ``E - H^2/(2 I)`` (MuJoCo's
definition) and the linear formula evaluated on its state.

Usage: ``python scripts/rotating_reference_study.py [--ei EI] [--duration S]
[--n-segments N] [--cases fig6 ...]`` (~1 min at the defaults).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from spaceslew.control.base import Target
from spaceslew.control.registry import build_controller
from spaceslew.io.table import format_table
from spaceslew.params import SpacecraftParams
from spaceslew.sim.plants import RotatingReferencePlant
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.simulate import _metadata, default_duration, run, slew
from spaceslew.studies.validate import Thresholds, compare_runs, validation_cases


class _RecordingPlant(RotatingReferencePlant):
    """Also records the linear elastic energy formula at every sample."""

    def reset(self):  # noqa: ANN201
        self.linear_energy: list[float] = []
        return super().reset()

    def sample(self):  # noqa: ANN201
        self.linear_energy.append(self.plant.linear_elastic_energy)
        return super().sample()


def run_rotating(scenario: Scenario) -> tuple[SlewResult, np.ndarray]:
    """``scenario`` on the rotating reference; also the linear-formula energy series."""
    target = Target(acceleration=scenario.target_acceleration)
    controller = build_controller(
        scenario.law, scenario.design_params, scenario.settings, scenario.control_dt
    )
    plant = _RecordingPlant(
        scenario.spacecraft,
        target,
        scenario.initial_error,
        scenario.initial_error_rate,
        scenario.control_dt,
    )
    duration = scenario.duration or default_duration(scenario)
    series, coordinates = slew(plant, controller, target, duration)
    meta = _metadata(scenario, plant, controller, duration)
    return SlewResult(series, plant.coordinate_name, coordinates, meta), np.array(
        plant.linear_energy
    )


def with_energy(result: SlewResult, energy: np.ndarray) -> SlewResult:
    """A copy of ``result`` whose elastic-energy series is ``energy`` (J)."""
    series = {**result.series, "elastic_energy": energy}
    return dataclasses.replace(result, series=series)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ei", type=float, default=None, help="flexural rigidity, N*m^2")
    parser.add_argument("--duration", type=float, default=None, help="s (default: each case's)")
    parser.add_argument("--n-segments", type=int, default=None, help="MuJoCo segments")
    parser.add_argument("--cases", nargs="*", default=None, help="subset of fig3 fig4 fig6")
    args = parser.parse_args()
    params = SpacecraftParams() if args.ei is None else SpacecraftParams(flexural_rigidity=args.ei)
    print(f"EI = {params.flexural_rigidity} N*m^2, MuJoCo n_segments = {args.n_segments}")
    head = ["case", "reference", "max |d theta| (deg)", "dE (relative)", "d settle (s)", ""]
    rows = []
    for name, scenario in validation_cases(args.duration).items():
        if args.cases and name not in args.cases:
            continue
        scenario = scenario.with_(spacecraft=params, n_segments=args.n_segments)
        mj = run(scenario.with_(plant="mujoco"))
        linear = run(scenario.with_(plant="modal"))
        rotating, linear_formula = run_rotating(scenario)
        references = (
            ("linear", linear),
            ("rotating", rotating),
            ("rotating, lin. E", with_energy(rotating, linear_formula)),
        )
        for label, reference in references:
            angle, energy, settle = compare_runs(name, mj, reference, Thresholds())
            ok = all(check.passed for check in (angle, energy, settle))
            values = (f"{angle.value:.5f}", f"{energy.value:.4f}", f"{settle.value:.4g}")
            rows.append([name, label, *values, "PASS" if ok else "FAIL"])
        peak = float(np.max(np.abs(mj.hub_rate)))
        print(f"{name}: peak |hub rate| {peak:.3f} rad/s")
    print(format_table(head, rows, left=2))


if __name__ == "__main__":
    main()
