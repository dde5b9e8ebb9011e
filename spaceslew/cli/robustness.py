"""``spaceslew robustness``: laws designed on the nominal spacecraft, flown on dispersed ones.

Plants: EI +-20 %, hub inertia +-10 %, linear density +-10 %, by seeded Monte Carlo
(``--samples N --seed S``) or on the 27-point grid of {-, 0, +} (``--grid``). Prints,
per law, the median, 90th percentile and maximum of the settle time, of its ratio to
t_rigid and of the residual elastic energy. The runs go in parallel over the cores.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    DEFAULT_ANGLE_DEG,
    add_discretisation_options,
    add_parallel_options,
    add_spacecraft_option,
    non_negative_int,
    output_dir,
    positive_int,
    print_json,
    slew_angle,
    spacecraft_from_args,
    staged_output,
)
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import PLANTS, rest_to_rest

RESULT_FILE = "robustness.json"


def register(subparsers: Any) -> None:
    from spaceslew.studies.robustness import DEFAULT_LAWS, DEFAULT_SAMPLES

    parser = subparsers.add_parser(
        "robustness",
        help="dispersed plants, nominal designs: settle-time and energy distributions",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--angle", type=slew_angle, default=DEFAULT_ANGLE_DEG, metavar="DEG")
    parser.add_argument("--plant", choices=PLANTS, default="modal")
    add_spacecraft_option(parser)
    sampling = parser.add_mutually_exclusive_group()
    sampling.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES)
    sampling.add_argument("--grid", action="store_true", help="the 27-plant grid instead")
    parser.add_argument("--seed", type=non_negative_int, default=0, help="Monte Carlo seed")
    parser.add_argument("--laws", nargs="+", default=list(DEFAULT_LAWS), metavar="LABEL")
    parser.add_argument(
        "--tuned", metavar="FILE.toml", default=None, help="smooth-tuned settings file"
    )
    add_discretisation_options(parser)
    add_parallel_options(parser)
    parser.add_argument("--json", action="store_true", help="print the study as JSON")
    parser.add_argument(
        "--out", type=output_dir, metavar="DIR", default=None, help=f"write DIR/{RESULT_FILE}"
    )
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.compare import write_json
    from spaceslew.studies.robustness import (
        format_summary,
        grid_plants,
        monte_carlo_plants,
        robustness_entries,
        study,
    )

    nominal = spacecraft_from_args(args)
    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    entries = robustness_entries(args.laws, tuned)
    if args.grid:
        plants = grid_plants(nominal)
    else:
        plants = monte_carlo_plants(nominal, args.samples, args.seed)
    base = rest_to_rest(
        args.angle,
        spacecraft=nominal,
        plant=args.plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
    )
    with staged_output(args.out, [RESULT_FILE]) as staging:
        result = study(base, plants, entries, args.workers, progress=not args.quiet)
        document = result.as_dict()
        if staging is not None:
            write_json(document, Path(staging) / RESULT_FILE)
    if args.json:
        print_json(document)
        return 0
    how = "grid" if args.grid else f"Monte Carlo, {args.samples} samples, seed {args.seed}"
    sys.stdout.write(f"{args.angle:g} deg rest-to-rest, {args.plant} plant, {how}\n")
    sys.stdout.write(format_summary(result) + "\n")
    return 0
