"""``spaceslew validate``: the MuJoCo plant against the modal reference (exit 1 on failure)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    add_run_limit_options,
    add_spacecraft_option,
    positive_int,
    print_json,
    spacecraft_from_args,
)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "validate", help="cross-validate MuJoCo against the modal model", description=__doc__
    )
    add_spacecraft_option(parser)
    parser.add_argument(
        "--n-segments",
        type=positive_int,
        default=None,
        help="MuJoCo segments per appendage (default: the model's)",
    )
    add_run_limit_options(parser, unstable=False)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.validate import format_report, validate

    def progress(case: str) -> None:
        sys.stderr.write(f"validate: running {case} on MuJoCo and the modal references\n")

    report = validate(
        spacecraft_from_args(args), args.n_segments, progress=progress, force=args.force
    )
    if args.json:
        print_json(report.to_dict())
    else:
        sys.stdout.write(format_report(report) + "\n")
    return 0 if report.passed else 1
