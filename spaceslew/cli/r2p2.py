"""``spaceslew r2p2``: one slew of the R2P2 two-body system (paper, Figs 7-8, eqs 49-57).

Scenarios: ``synchronized`` (the whole system turns as one; U_A saturates, phi and Y
kept still) and ``flexible-only`` (body B turns, A's attitude held; U_B saturates).
Plants: ``mujoco`` (flexible appendages on B, through dm_control) or ``rigid`` (the
nonlinear rigid two-body model, on which the derived limits are exact). Prints the
metrics (``--json``: one JSON document), writes ``result.npz`` + ``summary.json`` with
``--out`` and, with ``--rerun``, ``replay.rrd`` showing both bodies and the joint.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from spaceslew.cli.common import (
    add_run_limit_options,
    finite_float,
    output_dir,
    positive_int,
    run_limits,
)
from spaceslew.cli.slew import SMOOTH_FLAGS, add_smooth_options, run_and_save
from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.control.multibody import SCENARIOS
from spaceslew.params import DEFAULT_R2P2, R2P2Params
from spaceslew.r2p2.scenario import DEFAULT_ANGLE_DEG, PLANTS, R2P2Scenario, default_settings


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "r2p2",
        help="slew the R2P2 two-body system (synchronised or flexible body only)",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--scenario", choices=SCENARIOS, required=True)
    parser.add_argument(
        "--angle",
        type=finite_float,
        default=DEFAULT_ANGLE_DEG,
        metavar="DEG",
        help="B's rest-to-rest slew",
    )
    parser.add_argument(
        "--offset", type=finite_float, default=0.0, metavar="M", help="initial joint offset Y0"
    )
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        default="mujoco",
        help="mujoco: flexible B (MuJoCo); rigid: the nonlinear rigid two-body model",
    )
    parser.add_argument(
        "--params",
        metavar="FILE.toml",
        default=None,
        help="R2P2 parameters ([r2p2] table); default: the project's default",
    )
    parser.add_argument(
        "--omega-n",
        type=finite_float,
        default=None,
        metavar="RAD/S",
        help="cutoff of the lateral damping, eq (57) (default: a decade below B's "
        "clamped-appendage frequency)",
    )
    add_smooth_options(parser)
    parser.add_argument(
        "--n-segments", type=positive_int, default=None, help="MuJoCo segments per appendage"
    )
    parser.add_argument(
        "--duration",
        type=finite_float,
        default=None,
        metavar="S",
        help="run length in s (default: 2.5 t_rigid + 5 s)",
    )
    parser.add_argument("--control-dt", type=finite_float, default=DEFAULT_CONTROL_DT, metavar="S")
    add_run_limit_options(parser)
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="write result.npz and summary.json here",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument(
        "--rerun", action="store_true", help="also write DIR/replay.rrd (needs --out)"
    )
    parser.set_defaults(func=run_command)


def _params(path: str | None) -> R2P2Params:
    return DEFAULT_R2P2 if path is None else R2P2Params.from_toml(path)


def scenario_from_args(args: argparse.Namespace) -> R2P2Scenario:
    """The :class:`spaceslew.r2p2.scenario.R2P2Scenario` of the flags."""
    flags = {key: getattr(args, key) for key in SMOOTH_FLAGS if getattr(args, key) is not None}
    return R2P2Scenario(
        params=_params(args.params),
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

    scenario = scenario_from_args(args)
    run_and_save(args, lambda: run(scenario))
    return 0
