"""``spaceslew figures``: the paper's figures on the default (or a given) spacecraft;
``--with-studies`` adds the limits study's sensitivity and Pareto figures (modal plant,
its sweep run as batches), and ``--only NAME ...`` makes the named figures of either set.

Writes ``fig2.png`` ... into ``--out``, each figure's runs beside it (``fig3/result.npz``,
``summary.json``, ``replay.rrd``) and ``report.md`` with the spacecraft and the metrics
of every run. docs/reproducing.md maps each figure of the paper to its command. A
progress bar is drawn on stderr.
"""

from __future__ import annotations

import argparse
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_n_segments_option,
    add_plant_option,
    add_quiet_option,
    add_run_limit_options,
    add_spacecraft_option,
    output_dir,
    refuse_segments_without_mujoco,
    spacecraft_from_args,
)
from spaceslew.sim.scenario import PLANTS


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "figures", __doc__)
    parser.add_argument(
        "--out", type=output_dir, required=True, metavar="DIR", help="output directory (required)"
    )
    add_plant_option(parser, PLANTS, "mujoco", "plant of every single-body run")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="shorter runs at a coarser control period (a smoke test, not the figures)",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        default=None,
        help="make only these figures, e.g. fig3 fig8 or pareto; an unknown name lists them "
        "(default: the paper's figures)",
    )
    parser.add_argument(
        "--with-studies",
        action="store_true",
        help="also the study figures (sensitivity, pareto: the limits study's sweep on the "
        "modal plant)",
    )
    add_spacecraft_option(parser)
    add_n_segments_option(parser)
    parser.add_argument(
        "--no-replay", action="store_true", help="do not write replay.rrd beside each run"
    )
    add_quiet_option(parser)
    add_run_limit_options(parser, unstable=False)
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.studies.figures import CATALOGUE, default_names, run_in_parallel
    from spaceslew.viz.figures import FigureOptions, make_figures

    refuse_segments_without_mujoco(args, args.plant)
    for name in args.only or []:
        CATALOGUE.spec(name)  # unknown names fail before anything runs
    names = args.only or default_names(args.with_studies)
    options = FigureOptions(
        plant=args.plant,
        quick=args.quick,
        spacecraft=spacecraft_from_args(args),
        n_segments=args.n_segments,
        replays=not args.no_replay,
        force=args.force,
    )
    report = make_figures(args.out, options, names, not args.quiet, CATALOGUE, run_in_parallel)
    for path in [*report.pngs, report.report]:
        print(path)
    return 0
