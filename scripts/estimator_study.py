"""The hub estimator's consistency (NEES) and noise reduction on the design plant.

The design spacecraft on the modal plant (7 modes) under the 3-mode time-optimal 15 deg
profile, the reference sensors with one sample of delay (100 Hz, 5 arcsec, 0.15 deg/h^0.5,
1 deg/h), one seed per run (:mod:`spaceslew.studies.estimator_consistency`): the fraction
of the gyro sample instants whose mean NEES over the runs lies in its 95 % chi-square band,
and the RMS hub-rate and hub-angle errors of the estimate against the raw sensors', over
the run and over the rest after the manoeuvre.

    PYTHONPATH=$PWD python scripts/estimator_study.py [--seeds 50] [--duration 8]
        [--profile-modes 3]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from spaceslew.studies.estimator_consistency import consistency


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50, help="runs (default 50)")
    parser.add_argument("--duration", type=float, default=8.0, help="s per run (default 8)")
    parser.add_argument(
        "--profile-modes", type=int, default=3, help="modes the profile cancels (default 3)"
    )
    args = parser.parse_args()
    result = consistency(args.seeds, args.duration, profile_modes=args.profile_modes)
    low, high = result.band
    print(
        f"{args.seeds} runs of {args.duration:g} s, {args.profile_modes}-mode profile, "
        f"manoeuvre {result.manoeuvre_s:.3f} s"
    )
    print(f"mean NEES (2 dof) over the runs at {result.t.size} gyro instants:")
    print(f"  95 % band [{low:.3f}, {high:.3f}]; inside: {100 * result.inside:.1f} %")
    quartiles = np.percentile(result.mean_nees, [5, 50, 95])
    print(f"  its 5/50/95th percentiles over time: {', '.join(f'{q:.3f}' for q in quartiles)}")
    for window in ("run", "rest"):
        rate, gyro = result.rate_rms[f"estimate_{window}"], result.rate_rms[f"gyro_{window}"]
        angle = result.angle_rms[f"estimate_{window}"]
        attitude = result.angle_rms[f"attitude_{window}"]
        print(
            f"{window:>4}: hub rate RMS error {math.degrees(rate):.3g} deg/s (gyro "
            f"{math.degrees(gyro):.3g}, ratio {rate / gyro:.3f}); hub angle "
            f"{math.degrees(angle) * 3600:.3g} arcsec (attitude "
            f"{math.degrees(attitude) * 3600:.3g}, ratio {angle / attitude:.3f})"
        )
        modelled = result.rate_rms[f"modelled_{window}"]
        print(
            f"      against the modes it carries (rigid, 1-3): hub rate "
            f"{math.degrees(modelled):.3g} deg/s (ratio to the gyro {modelled / gyro:.3f})"
        )


if __name__ == "__main__":
    main()
