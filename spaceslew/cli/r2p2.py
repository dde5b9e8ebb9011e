"""``spaceslew r2p2``: one slew of the R2P2 two-body system (paper, Figs 7-8, eqs 49-57).

Scenarios: ``synchronized`` (the whole system turns as one; U_A saturates, phi and Y
kept still) and ``flexible-only`` (body B turns, A's attitude held; U_B saturates).
Plants: ``mujoco`` (flexible appendages on B, through dm_control) or ``rigid`` (the
nonlinear rigid two-body model, on which the derived limits are exact). Prints the
metrics (``--json``: one JSON document), writes ``result.npz`` + ``summary.json`` with
``--out`` and, with ``--rerun``, ``replay.rrd`` showing both bodies and the joint.
The ``--params`` file may hold, beside ``[r2p2]``, a spacecraft file's ``[structure]``,
``[actuator]`` and ``[sensors]`` tables (docs/hardware.md, "The R2P2 system"): B's damping,
the motors' drives, B's attitude sensor and gyro.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from spaceslew.cli.common import (
    add_command,
    add_control_dt_option,
    add_duration_option,
    add_json_option,
    add_n_segments_option,
    add_plant_option,
    add_quiet_option,
    add_run_limit_options,
    finite_float,
    output_dir,
    refuse_segments_without_mujoco,
    run_limits,
)
from spaceslew.cli.slew import SMOOTH_FLAGS, add_smooth_options, run_and_save
from spaceslew.control.multibody import SCENARIOS
from spaceslew.errors import ParameterError
from spaceslew.models.segments import R2P2_DEFAULT_N_SEGMENTS
from spaceslew.r2p2.hardware import load_r2p2_file
from spaceslew.r2p2.scenario import (
    DEFAULT_ANGLE_DEG,
    PLANTS,
    R2P2_SMOOTH_SETTINGS,
    R2P2Scenario,
    default_settings,
)


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "r2p2", __doc__)
    parser.add_argument(
        "--scenario",
        choices=SCENARIOS,
        required=True,
        help=f"which body turns: {' or '.join(SCENARIOS)} (required)",
    )
    parser.add_argument(
        "--angle",
        type=finite_float,
        default=DEFAULT_ANGLE_DEG,
        metavar="DEG",
        help="B's rest-to-rest slew in deg; 0 only with a non-zero --offset "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--offset",
        type=finite_float,
        default=0.0,
        metavar="M",
        help="initial lateral joint offset Y0 in m (default: %(default)s)",
    )
    add_plant_option(
        parser, PLANTS, "mujoco", "plant (mujoco: B flexible; rigid: the nonlinear rigid model)"
    )
    parser.add_argument(
        "--params",
        metavar="FILE.toml",
        default=None,
        help="R2P2 parameters, SI units, in an [r2p2] table, and optionally the hardware "
        "flown in [structure], [actuator] and [sensors] tables, the keys of a spacecraft "
        "file (docs/hardware.md) (default: the project's, spaceslew.params.R2P2Params, with "
        "the paper's ideal hardware)",
    )
    parser.add_argument(
        "--omega-n",
        type=finite_float,
        default=None,
        metavar="RAD/S",
        help="cutoff of the lateral damping, eq (57), in rad/s (default: a decade below "
        "B's clamped-appendage frequency)",
    )
    add_smooth_options(parser, R2P2_SMOOTH_SETTINGS)
    add_n_segments_option(parser, R2P2_DEFAULT_N_SEGMENTS)
    add_duration_option(parser)
    add_control_dt_option(parser)
    add_run_limit_options(parser)
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="write result.npz and summary.json here, only if the run completes "
        "(default: nothing written)",
    )
    add_json_option(parser)
    parser.add_argument(
        "--rerun", action="store_true", help="also write DIR/replay.rrd (needs --out)"
    )
    add_quiet_option(parser)
    parser.set_defaults(func=run_command)


def scenario_from_args(args: argparse.Namespace) -> R2P2Scenario:
    """The :class:`spaceslew.r2p2.scenario.R2P2Scenario` of the flags."""
    flags = {key: getattr(args, key) for key in SMOOTH_FLAGS if getattr(args, key) is not None}
    params, hardware = load_r2p2_file(args.params)
    return R2P2Scenario(
        params=params,
        hardware=hardware,
        scenario=args.scenario,
        plant=args.plant,
        angle=math.radians(args.angle),
        offset=args.offset,
        settings={**default_settings(), **flags},
        omega_n=args.omega_n,
        n_segments=args.n_segments,
        duration=args.duration,
        control_dt=args.control_dt,
        **run_limits(args),
    )


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.r2p2.simulate import run

    refuse_segments_without_mujoco(args, args.plant)
    if args.angle == 0.0 and args.offset == 0.0:
        raise ParameterError("--angle 0 with --offset 0 leaves nothing to do: give either")
    scenario = scenario_from_args(args)
    run_and_save(args, lambda: run(scenario, progress=not args.quiet))
    return 0
