"""``spaceslew modes``: total inertia and antisymmetric natural frequencies.

Frequencies of the modal reference model (finite elements, eqs 1-3) and of the
linearised MuJoCo model side by side, with the MuJoCo model's error against the modal
one. --json prints the same as one JSON object (modal_hz, mujoco_hz, n_segments).

With a --spacecraft file's hardware tables, each flexible mode also gets what the
hardware does to it: ``[structure]``, its damping ratio zeta (1; the modal model's, the
MuJoCo chain matches it at mode 1, docs/hardware-damping.md); ``[actuator]``, the motor
lag's gain 1/sqrt(1 + (2 pi f tau)^2) at the mode's frequency f (1); ``[sensors]``,
whether the mode is above the sensors' Nyquist frequency 1/(2 T) (T the sample period),
so that it aliases in what the law sees.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_json_option,
    add_n_segments_option,
    add_spacecraft_option,
    positive_int,
    print_json,
)
from spaceslew.io.table import format_table
from spaceslew.models.segments import DEFAULT_N_SEGMENTS
from spaceslew.params import Hardware, load_spacecraft_file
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

    params, hardware = load_spacecraft_file(args.spacecraft)
    n_modes = args.n_modes
    n_segments = args.n_segments or DEFAULT_N_SEGMENTS
    modal_hz = [float(f) for f in build_modal_model(params, n_modes=n_modes).frequencies_hz]
    mujoco_hz = [float(f) for f in mujoco_frequencies_hz(params, n_segments, n_modes)]
    document: dict[str, Any] = {
        "total_inertia": params.total_inertia,
        "modal_hz": modal_hz,
        "n_segments": n_segments,
        "mujoco_hz": mujoco_hz,
        **hardware_columns(hardware, modal_hz),
    }
    if args.json:
        print_json(document)
    else:
        print_table(document)
    return 0


def hardware_columns(hardware: Hardware, modal_hz: list[float]) -> dict[str, list[Any]]:
    """Per mode (the rigid mode: None), what each non-ideal hardware table does to it
    (module docstring): ``damping_ratio``, ``motor_gain``, ``aliased``."""
    flexible = list(enumerate(modal_hz))[1:]
    columns: dict[str, list[Any]] = {}
    if not hardware.structure.is_ideal:
        columns["damping_ratio"] = [None] + [hardware.structure.ratio(i) for i, _ in flexible]
    tau = hardware.actuator.motor_time_constant
    if tau > 0.0:
        gains = [1.0 / math.sqrt(1.0 + (2.0 * math.pi * f * tau) ** 2) for _, f in flexible]
        columns["motor_gain"] = [None, *gains]
    period = hardware.sensors.sample_period
    if period > 0.0:
        columns["aliased"] = [None] + [f > 0.5 / period for _, f in flexible]
    return columns


_HEADS = {"damping_ratio": "zeta", "motor_gain": "motor gain", "aliased": "above Nyquist"}


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:.4g}"


def print_table(document: dict[str, Any]) -> None:
    extra = [key for key in _HEADS if key in document]
    head = [
        "mode", "modal (Hz)", f"MuJoCo N={document['n_segments']} (Hz)", "MuJoCo error (%)",
        *(_HEADS[key] for key in extra),
    ]  # fmt: skip
    rows = [
        [
            f"{i} (rigid)" if i == 0 else f"flexible {i}",
            f"{f_modal:.6f}",
            f"{f_mj:.6f}",
            "-" if f_modal == 0 else f"{100 * (f_mj - f_modal) / f_modal:+.4f}",
            *(_cell(document[key][i]) for key in extra),
        ]
        for i, (f_modal, f_mj) in enumerate(
            zip(document["modal_hz"], document["mujoco_hz"], strict=True)
        )
    ]
    sys.stdout.write(
        f"total inertia (appendages rigid): {document['total_inertia']:.6g} kg·m²\n"
        + format_table(head, rows)
        + "\n"
    )
