"""``spaceslew limits``: the physical limit and every law against it, one table.

Rows: the rigid minimum time, the time-optimal profiles of 1, 2 and 3 flexible modes, the
robust time-optimal one, the ZV, ZVD and EI shaped bang-bang, the terminal LQR, the
paper's smooth law (Fig 3, Fig 4 and tuned settings: ``--tuned FILE`` from ``spaceslew
tune``, default the built-in tuned settings) and the tracked time-optimal law. Columns:
the planned manoeuvre time, settle time and residual elastic energy on the modal and the
MuJoCo plants (ratios to t_rigid and to the rigid bang-bang's energy), and the robustness
width: the first-mode frequency-error band (%) keeping the residual energy on the modal
plant below 5 % of the rigid bang-bang's. Every run goes in parallel over the cores.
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
    finite_float,
    output_dir,
    print_json,
    slew_angle,
    spacecraft_from_args,
)
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import rest_to_rest

RESULT_FILE = "limits.json"


def register(subparsers: Any) -> None:
    from spaceslew.studies.limits import DEFAULT_MAX_ERROR_PCT, DEFAULT_STEP_PCT

    parser = subparsers.add_parser(
        "limits",
        help="time-optimal limit and every law against it: times, energies, robustness",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--angle", type=slew_angle, default=DEFAULT_ANGLE_DEG, metavar="DEG", help="slew angle"
    )
    add_spacecraft_option(parser)
    parser.add_argument(
        "--tuned", metavar="FILE.toml", default=None, help="smooth-tuned settings file"
    )
    parser.add_argument(
        "--max-error",
        type=finite_float,
        default=DEFAULT_MAX_ERROR_PCT,
        metavar="PCT",
        help="frequency-error sweep from -PCT to +PCT %%",
    )
    parser.add_argument(
        "--step", type=finite_float, default=DEFAULT_STEP_PCT, metavar="PCT", help="sweep step %%"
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
    from spaceslew.studies.limits import format_table, limit_entries, limits, sweep_errors

    errors = sweep_errors(args.max_error, args.step)  # bad values fail before any run
    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    base = rest_to_rest(
        args.angle,
        spacecraft=spacecraft_from_args(args),
        n_segments=args.n_segments,
        control_dt=args.control_dt,
    )
    study = limits(
        base, limit_entries(tuned), errors, workers=args.workers, progress=not args.quiet
    )
    document = study.as_dict()
    if args.out:
        write_json(document, Path(args.out) / RESULT_FILE)
    if args.json:
        print_json(document)
        return 0
    sys.stdout.write(f"{args.angle:g} deg rest-to-rest\n{format_table(document)}\n")
    return 0
