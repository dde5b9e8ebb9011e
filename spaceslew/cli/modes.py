"""``spaceslew modes``: total inertia and antisymmetric natural frequencies.

Frequencies of the modal reference model (finite elements, eqs 1-3) and, with
``--n-segments``, of the linearised MuJoCo model side by side.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spaceslew.cli.common import (
    add_spacecraft_option,
    positive_int,
    print_json,
    spacecraft_from_args,
)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "modes", help="natural frequencies of the spacecraft", description=__doc__
    )
    add_spacecraft_option(parser)
    parser.add_argument(
        "--n-modes",
        type=positive_int,
        default=None,
        help="modes to list, rigid mode included (default 7, as the paper)",
    )
    parser.add_argument(
        "--n-segments",
        type=positive_int,
        default=None,
        help="also linearise the MuJoCo model with N segments per appendage",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.reference.modal import DEFAULT_N_MODES, build_modal_model

    params = spacecraft_from_args(args)
    n_modes = args.n_modes or DEFAULT_N_MODES
    modal_hz = [float(f) for f in build_modal_model(params, n_modes=n_modes).frequencies_hz]
    document: dict[str, Any] = {"total_inertia": params.total_inertia, "modal_hz": modal_hz}
    if args.n_segments is not None:
        from spaceslew.models.mjcf import mujoco_frequencies_hz

        mujoco_hz = mujoco_frequencies_hz(params, args.n_segments, n_modes)
        document["n_segments"] = args.n_segments
        document["mujoco_hz"] = [float(f) for f in mujoco_hz]
    if args.json:
        print_json(document)
    else:
        print_table(document)
    return 0


def print_table(document: dict[str, Any]) -> None:
    out = sys.stdout
    out.write(f"total inertia (appendages rigid): {document['total_inertia']:.6g} kg*m^2\n")
    mujoco_hz = document.get("mujoco_hz")
    header = "mode   modal [Hz]" + (
        f"   MuJoCo N={document['n_segments']} [Hz]   error" if mujoco_hz else ""
    )
    out.write(header + "\n")
    for i, f_modal in enumerate(document["modal_hz"]):
        line = f"{i + 1:>4}   {f_modal:10.6f}"
        if mujoco_hz:
            f_mj = mujoco_hz[i]
            error = "" if f_modal == 0 else f"   {100 * (f_mj - f_modal) / f_modal:+.4f} %"
            line += f"   {f_mj:18.6f}{error}"
        out.write(line + "\n")
