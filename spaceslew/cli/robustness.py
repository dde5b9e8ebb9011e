"""``spaceslew robustness``: laws designed on the nominal spacecraft, flown on dispersed ones.

Plants: EI +-20 %, hub inertia +-10 %, linear density +-10 %, by seeded Monte Carlo
(--samples N --seed S), a campaign preset: the draws are those of the equivalent
`spaceslew campaign` spec (uniform dispersions, run i from SeedSequence(S) child i), the
runs go through the campaign engine, and --out DIR gets its runs.parquet, campaign.json
and figures/ beside robustness.json; or on the 27-point grid of {-, 0, +} (--grid). Runs
on the modal plant by default (`spaceslew slew` defaults to MuJoCo): --plant mujoco flies
the same study on MuJoCo. Prints, per law, the median, 90th percentile and maximum of the
settle time (s), of its ratio to t_rigid, of the residual elastic energy (J) and of the
final error (deg), and how many runs never settled. The runs go as batches, one per law.
"""

from __future__ import annotations

import argparse
import sys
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
    add_tuned_option,
    craft_from_args,
    hardware_heading,
    non_negative_int,
    positive_int,
    print_json,
    refuse_segments_without_mujoco,
    registered_labels,
    staged_output,
    user_law_entries,
)
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import PLANTS, rest_to_rest
from spaceslew.studies.defaults import ROBUSTNESS_LAWS, ROBUSTNESS_SAMPLES

RESULT_FILE = "robustness.json"
#: The campaign's outputs a Monte Carlo study writes beside RESULT_FILE.
CAMPAIGN_FILES = ("runs.parquet", "campaign.json", "figures")


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "robustness", __doc__)
    add_angle_option(parser)
    add_plant_option(parser, PLANTS, "modal", "plant of every run")
    add_spacecraft_option(parser)
    sampling = parser.add_mutually_exclusive_group()
    sampling.add_argument(
        "--samples",
        type=positive_int,
        default=ROBUSTNESS_SAMPLES,
        metavar="N",
        help="Monte Carlo plants (default: %(default)s)",
    )
    sampling.add_argument(
        "--grid", action="store_true", help="the 27-plant grid instead of Monte Carlo"
    )
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="Monte Carlo seed, an integer >= 0 (default: %(default)s)",
    )
    parser.add_argument(
        "--laws",
        nargs="+",
        default=list(ROBUSTNESS_LAWS),
        metavar="LABEL",
        help="laws to fly, by their `spaceslew compare` label, or a user law module:Class or "
        "path/to/file.py:Class; an unknown label lists them "
        f"(default: {' '.join(ROBUSTNESS_LAWS)})",
    )
    add_tuned_option(parser)
    add_discretisation_options(parser)
    add_run_limit_options(parser, unstable=False)
    add_parallel_options(parser)
    add_json_option(parser, "the study")
    add_study_out_option(parser, [RESULT_FILE, *CAMPAIGN_FILES])
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.compare import write_json
    from spaceslew.studies.robustness import (
        check_cost,
        format_summary,
        grid_plants,
        monte_carlo_study,
        robustness_entries,
        study,
    )

    refuse_segments_without_mujoco(args, args.plant)
    craft = craft_from_args(args)
    nominal = craft["spacecraft"]
    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    users = user_law_entries(args.laws)
    entries = robustness_entries(registered_labels(args.laws), tuned) + users
    base = rest_to_rest(
        args.angle,
        **craft,
        plant=args.plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
        force=args.force,
    )
    check_cost(base, entries, 27 if args.grid else args.samples, args.workers)
    progress = not args.quiet
    with staged_output(args.out, [RESULT_FILE, *CAMPAIGN_FILES]) as staging:
        if args.grid:
            result = study(base, grid_plants(nominal), entries, args.workers, progress)
        else:
            result = monte_carlo_study(
                base, entries, args.samples, args.seed, args.angle, staging, args.workers, progress
            )
        document = result.as_dict()
        if staging is not None:
            write_json(document, Path(staging) / RESULT_FILE)
    if args.json:
        print_json(document)
        return 0
    how = "grid" if args.grid else f"Monte Carlo, {args.samples} samples, seed {args.seed}"
    sys.stdout.write(f"{args.angle:g} deg rest-to-rest, {args.plant} plant, {how}\n")
    sys.stdout.write(hardware_heading(base.hardware))
    sys.stdout.write(format_summary(result) + "\n")
    return 0
