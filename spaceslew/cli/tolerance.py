"""``spaceslew tolerance``: how much sensor noise and delay each closed-loop law tolerates.

The smooth law (Fig 3, Fig 4 and tuned settings) and the tracked and adaptive
time-optimal laws, designed on the nominal spacecraft, flown with reference sensors (a
5 arcsec star tracker and a tactical-grade gyro at 100 Hz, spaceslew.studies.tolerance)
whose noise is scaled by each --noise factor, and with each --delays delay (in 0.01 s
samples, no noise). Tabulates each law's tolerated noise factor and delay (the largest
swept value at and below which every run settles) and its pointing jitter; --out DIR
also draws tolerance.png. The --spacecraft file's [structure] and [actuator] are flown,
its [sensors] replaced by the sweep.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    add_angle_option,
    add_command,
    add_discretisation_options,
    add_json_option,
    add_parallel_options,
    add_plant_option,
    add_run_limit_options,
    add_spacecraft_option,
    add_study_out_option,
    craft_from_args,
    finite_float,
    hardware_heading,
    non_negative_int,
    positive_int,
    print_json,
    refuse_segments_without_mujoco,
    staged_output,
)
from spaceslew.params import SensorParams
from spaceslew.sim.scenario import PLANTS, rest_to_rest
from spaceslew.studies.defaults import TOLERANCE_DELAYS, TOLERANCE_NOISE_SCALES, TOLERANCE_SEEDS

RESULT_FILE = "tolerance.json"
FIGURE_FILE = "tolerance.png"


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "tolerance", __doc__)
    add_angle_option(parser)
    add_spacecraft_option(parser)
    add_plant_option(parser, PLANTS, "modal")
    parser.add_argument(
        "--noise",
        type=finite_float,
        nargs="+",
        default=list(TOLERANCE_NOISE_SCALES),
        metavar="K",
        help="factors on the reference sensors' noise, 1 (default: %(default)s)",
    )
    parser.add_argument(
        "--delays",
        type=non_negative_int,
        nargs="+",
        default=list(TOLERANCE_DELAYS),
        metavar="N",
        help="sensor delays, in reference sample periods of 0.01 s (default: %(default)s)",
    )
    parser.add_argument(
        "--seeds",
        type=positive_int,
        default=TOLERANCE_SEEDS,
        metavar="N",
        help="noise realisations per noise factor (default: %(default)s)",
    )
    add_discretisation_options(parser)
    add_run_limit_options(parser, unstable=False)
    add_parallel_options(parser)
    add_json_option(parser, "the study")
    add_study_out_option(parser, [RESULT_FILE, FIGURE_FILE])
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.sim.sensors import sample_period
    from spaceslew.studies.compare import write_json
    from spaceslew.studies.tolerance import (
        REFERENCE_SENSORS,
        check_sweeps,
        format_table,
        tolerance,
    )

    check_sweeps(args.noise, args.delays, args.seeds)  # bad values fail before any run
    refuse_segments_without_mujoco(args, args.plant)
    sample_period(REFERENCE_SENSORS, args.control_dt)
    base = rest_to_rest(
        args.angle,
        **craft_from_args(args),
        plant=args.plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
        force=args.force,
    )
    with staged_output(args.out, [RESULT_FILE, FIGURE_FILE]) as staging:
        study = tolerance(
            base, noise_scales=args.noise, delays=args.delays, seeds=args.seeds,
            workers=args.workers, progress=not args.quiet,
        )  # fmt: skip
        document = study.as_dict()
        if staging is not None:
            write_json(document, Path(staging) / RESULT_FILE)
            _draw(document, Path(staging) / FIGURE_FILE)
    if args.json:
        print_json(document)
        return 0
    sys.stdout.write(f"{args.angle:g} deg rest-to-rest, {args.plant} plant\n")
    flown = replace(base.hardware, sensors=SensorParams())  # the sweep's sensors replace its own
    sys.stdout.write(hardware_heading(flown))
    sys.stdout.write(format_table(study) + "\n")
    return 0


def _draw(document: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from spaceslew.viz.tolerance_plots import plot_tolerance

    figure = plot_tolerance(document)
    figure.savefig(path, dpi=100, format="png")
