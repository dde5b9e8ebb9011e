"""How well the first bang identifies the flown spacecraft (docs/identification.md).

Prints three markdown sections:

1. **identifiability**: on the nominal spacecraft with the reference sensors, per window,
   each fitted value's stated standard error against the spread of its errors over
   ``--seeds-nominal`` noise seeds, the z-scores and the mean correlation matrix
   (:func:`spaceslew.studies.identification.identifiability`), with the damping ratio
   fitted and held at the truth;
2. **corners**: on the 8 corners of the robustness box (EI +-20 %, hub inertia +-10 %,
   density +-10 %), the errors of the identified total inertia and first-mode frequency
   against the truth, with ideal sensors and with the reference sensors over
   ``--seeds`` seeds per corner, windows 0.9 s and 0.5 s (:func:`~spaceslew.studies.
   identification.corner_table`);
3. **other plants**: the same corners on the MuJoCo chain (N = 14, stiffness-proportional
   damping, stated to the fit) and the rotating modal plant, 0.9 s, exact samples and
   ``--seeds-plants`` reference seeds (:func:`~spaceslew.studies.identification.
   plant_table`);
4. **timing**: wall time of one ``identify`` call on ``--timing-runs`` runs (reference
   sensors, 0.9 s), one thread, ``--repeats`` times.

The reference sensors are those of :data:`spaceslew.studies.tolerance.REFERENCE_SENSORS`
(100 Hz, 5 arcsec, 0.15 deg/h^0.5 ARW, 1 deg/h bias instability) with one sample of
delay; the structure has a modal damping ratio of 0.005; the first bang is 0.97 u0 of a
15 deg slew of the default spacecraft, on the modal plant.

Usage: ``python scripts/identify_study.py [--seeds 20] [--seeds-nominal 200]
[--seeds-plants 3] [--timing-runs 1000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from threadpoolctl import threadpool_limits

from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.studies.identification import (
    SEEDS,
    WINDOWS_S,
    corner_table,
    fly_first_bang,
    format_corner_table,
    format_identifiability,
    format_plant_table,
    identifiability,
    plant_table,
)
from spaceslew.studies.robustness import monte_carlo_plants
from spaceslew.studies.tolerance import REFERENCE_SENSORS

SENSORS = replace(REFERENCE_SENSORS, delay_samples=1)


def timing(runs: int, repeats: int) -> list[float]:
    """s, the wall time of one identify call on ``runs`` dispersed runs, per repeat."""
    truth = monte_carlo_plants(DEFAULT_SPACECRAFT, runs, seed=1)
    sensors = [replace(SENSORS, seed=s) for s in range(runs)]
    flight = fly_first_bang(DEFAULT_SPACECRAFT, truth, WINDOWS_S[0], sensors)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        flight.identify(DEFAULT_SPACECRAFT, DEFAULT_CONTROL_DT)
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=SEEDS, help="noise seeds per corner")
    parser.add_argument("--seeds-nominal", type=int, default=200, help="seeds, nominal")
    parser.add_argument("--seeds-plants", type=int, default=3, help="seeds, other plants")
    parser.add_argument("--timing-runs", type=int, default=1000, help="runs of the timing")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of the timing")
    args = parser.parse_args()
    with threadpool_limits(1):
        print("## Identifiability (nominal spacecraft, reference sensors)\n")
        for window in WINDOWS_S:
            for hold in (False, True):
                study = identifiability(
                    DEFAULT_SPACECRAFT, SENSORS, window, args.seeds_nominal, hold_damping=hold
                )
                print(format_identifiability(study) + "\n")
        print("## Corners of the box\n")
        print(format_corner_table(corner_table(DEFAULT_SPACECRAFT, SENSORS, seeds=args.seeds)))
        print("\n## The MuJoCo chain and the rotating modal plant (0.9 s)\n")
        rows = plant_table(DEFAULT_SPACECRAFT, SENSORS, seeds=args.seeds_plants)
        print(format_plant_table(rows))
        times = timing(args.timing_runs, args.repeats)
        print(
            f"\n## Timing\n\nidentify on {args.timing_runs} runs, one thread: "
            f"{' '.join(f'{t:.2f}' for t in times)} s (median {np.median(times):.2f} s)"
        )


if __name__ == "__main__":
    main()
