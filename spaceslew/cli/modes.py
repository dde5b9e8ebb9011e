"""``spaceslew modes``: total inertia and antisymmetric natural frequencies.

Frequencies of the modal reference model (finite elements, eqs 1-3) and of the
linearised MuJoCo model side by side, with the MuJoCo model's error against the modal
one. --json prints the same as one JSON object (modal_hz, mujoco_hz, n_segments).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_json_option,
    add_n_segments_option,
    add_spacecraft_option,
    positive_int,
    print_json,
    spacecraft_from_args,
)
from spaceslew.io.table import format_table
from spaceslew.models.segments import DEFAULT_N_SEGMENTS
from spaceslew.reference.modal import DEFAULT_N_MODES


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "modes", __doc__)
    add_spacecraft_option(parser)
    parser.add_argument(
        "--n-modes",
        type=positive_int,
        default=DEFAULT_N_MODES,
        metavar="N",
        help="modes to list, rigid mode included (default: %(default)s, as the paper)",
    )
    add_n_segments_option(parser)
    add_json_option(parser, "the inertia and frequencies")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.models.mjcf import mujoco_frequencies_hz
    from spaceslew.reference.modal import build_modal_model

    params = spacecraft_from_args(args)
    n_modes = args.n_modes
    n_segments = args.n_segments or DEFAULT_N_SEGMENTS
    modal_hz = [float(f) for f in build_modal_model(params, n_modes=n_modes).frequencies_hz]
    mujoco_hz = [float(f) for f in mujoco_frequencies_hz(params, n_segments, n_modes)]
    document: dict[str, Any] = {
        "total_inertia": params.total_inertia,
        "modal_hz": modal_hz,
        "n_segments": n_segments,
        "mujoco_hz": mujoco_hz,
    }
    if args.json:
        print_json(document)
    else:
        print_table(document)
    return 0


def print_table(document: dict[str, Any]) -> None:
    head = ["mode", "modal (Hz)", f"MuJoCo N={document['n_segments']} (Hz)", "MuJoCo error (%)"]
    rows = [
        [
            str(i + 1),
            f"{f_modal:.6f}",
            f"{f_mj:.6f}",
            "-" if f_modal == 0 else f"{100 * (f_mj - f_modal) / f_modal:+.4f}",
        ]
        for i, (f_modal, f_mj) in enumerate(
            zip(document["modal_hz"], document["mujoco_hz"], strict=True)
        )
    ]
    sys.stdout.write(
        f"total inertia (appendages rigid): {document['total_inertia']:.6g} kg*m^2\n"
        + format_table(head, rows)
        + "\n"
    )
