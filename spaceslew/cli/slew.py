"""``spaceslew slew``: one closed-loop slew on the MuJoCo or the modal plant."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from collections.abc import Callable

from spaceslew.cli.common import (
    DEFAULT_ANGLE_DEG,
    add_discretisation_options,
    add_run_limit_options,
    add_spacecraft_option,
    finite_float,
    output_dir,
    print_json,
    run_limits,
    spacecraft_from_args,
    staged_output,
)
from spaceslew.control.registry import law_names
from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.results import RESULT_FILE, SUMMARY_FILE, SlewResult, save_result
from spaceslew.sim.scenario import FIG3_SETTINGS, PLANTS, Scenario

#: Smooth-law flags, named as the settings (units: T1 s, phi in the tanh unit's rate unit).
SMOOTH_FLAGS = ("T1", "alpha", "beta", "phi", "tanh_unit")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "slew",
        help="run one closed-loop slew",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_spacecraft_option(parser)
    parser.add_argument("--plant", choices=PLANTS, default="mujoco")
    parser.add_argument("--law", default="smooth", help=f"control law: {', '.join(law_names())}")
    add_motion_options(parser)
    add_smooth_options(parser)
    parser.add_argument(
        "--settings",
        metavar="FILE.toml",
        default=None,
        help="law settings from a TOML [settings] table (e.g. from `spaceslew tune`)",
    )
    add_discretisation_options(parser)
    parser.add_argument(
        "--duration",
        type=finite_float,
        default=None,
        metavar="S",
        help="run length in s (default: 2.5 t_rigid + 5 s)",
    )
    add_run_limit_options(parser)
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="the run's directory: result.npz, summary.json, manifest.json, replaced whole "
        "when the run completes",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument(
        "--rerun", action="store_true", help="also write DIR/replay.rrd (needs --out)"
    )
    parser.set_defaults(func=run_command)


def add_motion_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("initial condition and target (degrees)")
    group.add_argument(
        "--angle",
        type=finite_float,
        default=None,
        metavar="DEG",
        help=f"rest-to-rest slew by DEG (e0 = -DEG; default {DEFAULT_ANGLE_DEG})",
    )
    group.add_argument(
        "--initial-error",
        type=finite_float,
        default=None,
        metavar="DEG",
        help="initial error e0 (tracking; excludes --angle)",
    )
    group.add_argument("--initial-error-rate", type=finite_float, default=0.0, metavar="DEG/S")
    group.add_argument(
        "--target-accel",
        type=finite_float,
        default=0.0,
        metavar="DEG/S2",
        help="constant target acceleration",
    )


def add_smooth_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("smooth-law settings (paper eqs 11-22)")
    group.add_argument("--T1", type=finite_float, default=None, metavar="S", help="rise time T1")
    group.add_argument(
        "--alpha", type=finite_float, default=None, help="control smoothing, [0, 1)"
    )
    group.add_argument(
        "--beta", type=finite_float, default=None, help="switching-line smoothing, [0, 1)"
    )
    group.add_argument("--phi", type=finite_float, default=None, help="switching-line deadband")
    group.add_argument(
        "--tanh-unit",
        choices=("rad", "deg"),
        default=None,
        help="unit of e, e_dot, s inside the tanh arguments (default rad)",
    )


def initial_error_from_args(args: argparse.Namespace) -> tuple[float, float, float]:
    """(e0 rad, e_dot0 rad/s, target accel rad/s^2) from the motion flags."""
    if args.angle is not None and args.initial_error is not None:
        raise ParameterError("give either --angle (rest-to-rest) or --initial-error, not both")
    e0_deg = -(DEFAULT_ANGLE_DEG if args.angle is None else args.angle)
    if args.initial_error is not None:
        e0_deg = args.initial_error
    return (
        math.radians(e0_deg),
        math.radians(args.initial_error_rate),
        math.radians(args.target_accel),
    )


def settings_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Law settings: the smooth law (and its shaped variants) start from the paper's
    Fig 3 settings, then the --settings file, then explicit flags; other laws take no
    smooth-law flags."""
    from spaceslew.control.registry import takes_smooth_settings

    flags = {key: getattr(args, key) for key in SMOOTH_FLAGS if getattr(args, key) is not None}
    from_file = load_settings(args.settings, args.law) if args.settings else {}
    if not takes_smooth_settings(args.law):
        if flags:
            raise ParameterError(
                f"flags {sorted(flags)} apply to the smooth laws only, not {args.law!r}"
            )
        return from_file
    return {**FIG3_SETTINGS, **from_file, **flags}


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    e0, e_dot0, accel = initial_error_from_args(args)
    return Scenario(
        spacecraft=spacecraft_from_args(args),
        plant=args.plant,
        law=args.law,
        settings=settings_from_args(args),
        initial_error=e0,
        initial_error_rate=e_dot0,
        target_acceleration=accel,
        n_segments=args.n_segments,
        duration=args.duration,
        control_dt=args.control_dt,
        **run_limits(args),
    )


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.sim.simulate import run

    scenario = scenario_from_args(args)
    run_and_save(args, lambda: run(scenario))
    return 0


def check_output_flags(args: argparse.Namespace) -> None:
    """Refuse --rerun without --out before anything runs."""
    if args.rerun and not args.out:
        raise ParameterError("--rerun writes DIR/replay.rrd: give --out DIR too")


#: What a run writes into --out (beside manifest.json): an older run holding only these
#: may be replaced.
RUN_FILES = (RESULT_FILE, SUMMARY_FILE, "replay.rrd")


def run_and_save(args: argparse.Namespace, job: Callable[[], SlewResult]) -> SlewResult:
    """Run ``job`` with --out staged, then report the result.

    --out is locked and probed before the run and replaced whole by this run's files
    (result, summary, and with --rerun its replay) once everything is written.
    """
    check_output_flags(args)
    with staged_output(args.out, RUN_FILES) as staging:
        result = job()
        if staging is not None:
            save_run(result, Path(staging), args.rerun)
    report(result, args.json)
    return result


def save_run(result: SlewResult, directory: Path, with_replay: bool) -> None:
    """The run's files in ``directory`` (its replay too if ``with_replay``)."""
    save_result(result, directory)
    if with_replay:
        from spaceslew.viz.replay import REPLAY_FILE, write_replay

        write_replay(result, directory / REPLAY_FILE)  # dispatches two-body results


def report(result: SlewResult, as_json: bool) -> None:
    summary = result.summary()
    summary.pop("metadata")
    if as_json:
        print_json(summary)
        return
    width = max(len(key) for key in summary)
    for key, value in summary.items():
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        sys.stdout.write(f"{key:<{width}}  {shown}\n")
