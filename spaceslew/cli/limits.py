"""``spaceslew limits``: the physical limit and every law against it, one table.

Rows: the rigid minimum time, the time-optimal profiles of 1, 2 and 3 flexible modes, the
robust time-optimal one, the ZV, ZVD and EI shaped bang-bang, the terminal LQR, the
paper's smooth law (Fig 3, Fig 4 and tuned settings: --tuned FILE from `spaceslew
tune`, default the built-in tuned settings) and the tracked time-optimal law. Columns:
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
    add_angle_option,
    add_command,
    add_discretisation_options,
    add_json_option,
    add_parallel_options,
    add_rows_option,
    add_run_limit_options,
    add_spacecraft_option,
    add_study_out_option,
    add_tuned_option,
    craft_from_args,
    finite_float,
    print_json,
    registered_labels,
    staged_output,
    user_law_entries,
)
from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.studies.defaults import LIMITS_MAX_ERROR_PCT, LIMITS_STEP_PCT

RESULT_FILE = "limits.json"


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "limits", __doc__)
    add_angle_option(parser)
    add_spacecraft_option(parser)
    add_tuned_option(parser)
    add_rows_option(parser, "the rigid reference")
    parser.add_argument(
        "--max-error",
        type=finite_float,
        default=LIMITS_MAX_ERROR_PCT,
        metavar="PCT",
        help="first-mode frequency-error sweep from -PCT to +PCT, in %% (default: %(default)s)",
    )
    parser.add_argument(
        "--step",
        type=finite_float,
        default=LIMITS_STEP_PCT,
        metavar="PCT",
        help="step of the sweep, in %% (default: %(default)s)",
    )
    add_discretisation_options(parser)
    add_run_limit_options(parser, unstable=False)
    add_parallel_options(parser)
    add_json_option(parser, "the study")
    add_study_out_option(parser, [RESULT_FILE])
    parser.set_defaults(func=run_command)


def _entries(entries: list, laws: list[str] | None) -> list:
    """The rows of ``laws`` (the reference first, always), user laws appended."""
    labels = registered_labels(laws)
    if labels is None:
        return entries
    known = [e.label for e in entries]
    unknown = sorted(set(labels) - set(known))
    if unknown:
        raise ParameterError(f"unknown row(s) {unknown}; available: {known}")
    chosen = [e for k, e in enumerate(entries) if k == 0 or e.label in labels]
    return chosen + user_law_entries(laws)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.compare import write_json
    from spaceslew.studies.limits import format_table, limit_entries, limits, sweep_errors

    errors = sweep_errors(args.max_error, args.step)  # bad values fail before any run
    tuned = load_settings(args.tuned, "smooth") if args.tuned else None
    base = rest_to_rest(
        args.angle,
        **craft_from_args(args),
        n_segments=args.n_segments,
        control_dt=args.control_dt,
        force=args.force,
    )
    entries = _entries(limit_entries(tuned), args.laws)
    with staged_output(args.out, [RESULT_FILE]) as staging:
        study = limits(base, entries, errors, workers=args.workers, progress=not args.quiet)
        document = study.as_dict()
        if staging is not None:
            write_json(document, Path(staging) / RESULT_FILE)
    if args.json:
        print_json(document)
        return 0
    sys.stdout.write(f"{args.angle:g} deg rest-to-rest\n{format_table(document)}\n")
    return 0
