"""``spaceslew compare``: every law on the same spacecraft, slew and plant, one table.

Rows: bang-bang, the smooth law with the paper's Fig 3 and Fig 4 settings and with tuned
settings (``--tuned FILE``, written by ``spaceslew tune``; default: the built-in tuned
settings of spaceslew.studies.compare), the terminal LQR (privileged modal state), the ZV
and ZVD shaped bang-bang (two flexible modes), the open-loop time-optimal and robust
time-optimal profiles (three modes) and the tracked time-optimal law (hub only).
Columns: settle time and its ratio to t_rigid, residual elastic energy and its ratio to
bang-bang's, peak torque, sign changes. The runs go in parallel over the machine's cores.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    DEFAULT_ANGLE_DEG,
    add_discretisation_options,
    add_parallel_options,
    add_run_limit_options,
    add_spacecraft_option,
    finite_float,
    output_dir,
    print_json,
    run_limits,
    slew_angle,
    spacecraft_from_args,
    staged_output,
)
from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import PLANTS, rest_to_rest


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="run every law on the same slew and tabulate the metrics",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--angle",
        type=slew_angle,
        default=DEFAULT_ANGLE_DEG,
        metavar="DEG",
        help="rest-to-rest slew angle",
    )
    parser.add_argument("--plant", choices=PLANTS, default="mujoco")
    add_spacecraft_option(parser)
    parser.add_argument(
        "--tuned",
        metavar="FILE.toml",
        default=None,
        help="smooth-law settings of the smooth-tuned row (default: the built-in ones)",
    )
    parser.add_argument(
        "--laws",
        nargs="+",
        metavar="LABEL",
        default=None,
        help="only these rows (bang-bang, the energy reference, always runs)",
    )
    add_discretisation_options(parser)
    parser.add_argument(
        "--duration", type=finite_float, default=None, metavar="S", help="run length in s"
    )
    add_run_limit_options(parser)
    add_parallel_options(parser)
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="save DIR/<law>/ per run and DIR/compare.json",
    )
    parser.set_defaults(func=run_command)


def _entries(args: argparse.Namespace) -> list:
    from spaceslew.studies.compare import default_entries

    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    entries = default_entries(tuned)
    if args.laws is None:
        return entries
    known = [e.label for e in entries]
    unknown = sorted(set(args.laws) - set(known))
    if unknown:
        raise ParameterError(f"unknown row(s) {unknown}; available: {known}")
    return [e for e in entries if e.label == "bang-bang" or e.label in args.laws]


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.compare import COMPARE_FILE, compare, format_table, save_comparison

    entries = _entries(args)
    base = rest_to_rest(
        args.angle,
        spacecraft=spacecraft_from_args(args),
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
        sys.stdout.write(format_table(rows) + "\n")
    return 0
