"""``spaceslew compare``: every law on the same spacecraft, slew and plant, one table.

Rows: bang-bang, the smooth law with the paper's Fig 3 and Fig 4 settings and with tuned
settings (``--tuned FILE``, written by ``spaceslew tune``; default: the built-in tuned
settings of spaceslew.studies.compare), the terminal LQR (privileged modal state), the ZV
and ZVD shaped bang-bang (two flexible modes), the open-loop time-optimal and robust
time-optimal profiles (three modes) and the tracked time-optimal law (hub only).
Columns: settle time (s; "never" if the run has not settled by its end) and its ratio to
t_rigid, residual elastic energy (J) and its ratio to bang-bang's, peak torque (N·m),
torque sign changes, and whether the row meets the project's goal. The runs go in
parallel over the machine's cores.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    add_angle_option,
    add_command,
    add_discretisation_options,
    add_duration_option,
    add_json_option,
    add_parallel_options,
    add_plant_option,
    add_rows_option,
    add_run_limit_options,
    add_spacecraft_option,
    add_tuned_option,
    craft_from_args,
    hardware_heading,
    output_dir,
    print_json,
    refuse_segments_without_mujoco,
    registered_labels,
    run_limits,
    staged_output,
    user_law_entries,
)
from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import PLANTS, rest_to_rest


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "compare", __doc__)
    add_angle_option(parser)
    add_plant_option(parser, PLANTS, "mujoco")
    add_spacecraft_option(parser)
    add_tuned_option(parser)
    add_rows_option(parser, "bang-bang, the energy reference,")
    add_discretisation_options(parser)
    add_duration_option(parser)
    add_run_limit_options(parser)
    add_parallel_options(parser)
    add_json_option(parser, "the rows")
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="save DIR/<law>/ per run and DIR/compare.json (default: nothing written)",
    )
    parser.set_defaults(func=run_command)


def _entries(args: argparse.Namespace) -> list:
    from spaceslew.studies.compare import default_entries

    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    entries = default_entries(tuned)
    users = user_law_entries(args.laws)
    labels = registered_labels(args.laws)
    known = [e.label for e in entries]
    taken = sorted({e.label for e in users} & set(known))
    if taken:
        raise ParameterError(f"user law(s) named {taken} clash with the rows of the same name")
    if labels is None:
        return entries
    unknown = sorted(set(labels) - set(known))
    if unknown:
        raise ParameterError(f"unknown row(s) {unknown}; available: {known}")
    chosen = [e for e in entries if e.label == "bang-bang" or e.label in labels]
    return chosen + users


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.compare import COMPARE_FILE, compare, format_table, save_comparison

    refuse_segments_without_mujoco(args, args.plant)
    entries = _entries(args)
    base = rest_to_rest(
        args.angle,
        **craft_from_args(args),
        plant=args.plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
        duration=args.duration,
        **run_limits(args),
    )
    files = [COMPARE_FILE, *(entry.label for entry in entries)]
    with staged_output(args.out, files) as staging:
        rows, results = compare(base, entries, args.workers, progress=not args.quiet)
        if staging is not None:
            save_comparison(rows, results, staging)
    if args.json:
        print_json([row.as_dict() for row in rows])
    else:
        sys.stdout.write(f"{args.angle:g} deg rest-to-rest, {args.plant} plant\n")
        sys.stdout.write(hardware_heading(base.hardware))
        sys.stdout.write(format_table(rows) + "\n")
    return 0
