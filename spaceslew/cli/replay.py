"""``spaceslew replay``: a saved result as a rerun recording (``.rrd``).

Reads RESULT (a directory written by ``spaceslew slew --out`` or ``figures``, or its
``result.npz``) and writes the replay without opening a viewer; open it with
``rerun replay.rrd``. Nothing is re-simulated.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from spaceslew.cli.common import add_command, finite_float, output_file


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "replay", __doc__)
    parser.add_argument(
        "result", metavar="RESULT", help="result directory or its result.npz (required)"
    )
    parser.add_argument(
        "-o",
        "--out",
        type=output_file,
        metavar="OUT.rrd",
        default=None,
        help="file to write (default: replay.rrd beside the result)",
    )
    parser.add_argument(
        "--exaggeration",
        type=finite_float,
        default=1.0,
        metavar="X",
        help="factor on the elastic deflection in the 3D view, dimensionless "
        "(default: %(default)s, true scale)",
    )
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.sim.results import load_result
    from spaceslew.viz.replay import default_replay_path, write_replay

    result = load_result(args.result)
    out = Path(args.out) if args.out else default_replay_path(args.result)
    print(write_replay(result, out, exaggeration=args.exaggeration))
    return 0
