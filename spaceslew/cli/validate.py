"""``spaceslew validate``: the MuJoCo plant against the modal reference (exit 1 on failure).

Frequencies, then the paper's Fig 3, Fig 4 and Fig 6 slews on MuJoCo and on the modal
references under the same controller: hub angle (deg), elastic energy (relative) and
settle time (s) against their limits. Rows marked (info) are printed, not counted.
The report names the hardware flown; with noisy sensors both plants fly the same seeded
noise, --seeds of it, and the energy is judged against the spread across seeds
(docs/hardware.md, "validate under noise").
About a minute on 2 cores at the default 14 segments (40-65 s measured on a shared machine).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_json_option,
    add_n_segments_option,
    add_quiet_option,
    add_run_limit_options,
    add_spacecraft_option,
    craft_from_args,
    positive_int,
    print_json,
)
from spaceslew.studies.defaults import VALIDATE_NOISE_SEEDS


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "validate", __doc__)
    add_spacecraft_option(parser)
    add_n_segments_option(parser)
    add_run_limit_options(parser, unstable=False)
    parser.add_argument(
        "--seeds",
        type=positive_int,
        default=None,
        metavar="K",
        help="with noisy sensors, seeds of their noise flown by both plants (the file's "
        f"seed and the K - 1 after it; default: {VALIDATE_NOISE_SEEDS}; noise-free "
        "hardware flies one)",
    )
    add_json_option(parser, "the report")
    add_quiet_option(parser)
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.validate import format_report, validate

    def progress(case: str) -> None:
        sys.stderr.write(f"validate: running {case} on MuJoCo and the modal references\n")

    craft = craft_from_args(args)
    report = validate(
        craft["spacecraft"], args.n_segments, progress=None if args.quiet else progress,
        force=args.force, hardware=craft["hardware"], seeds=args.seeds,
        spacecraft_file=args.spacecraft,
    )  # fmt: skip
    if args.json:
        print_json(report.to_dict())
    else:
        sys.stdout.write(format_report(report) + "\n")
    return 0 if report.passed else 1
