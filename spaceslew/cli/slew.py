"""``spaceslew slew``: one closed-loop slew on the MuJoCo or the modal plant.

Rest to rest by --angle, or from --initial-error and --initial-error-rate towards a
target moving with --target-accel, under any registered law; the smooth law starts
from the paper's Fig 3 settings. Prints every metric with its unit (--json: the same as
one JSON document); a run that has not settled by its end shows "never" as its settle
time. --out DIR saves result.npz and summary.json (and, with --rerun, replay.rrd) once
the run has completed. A progress bar of simulated time shows on stderr for runs
longer than 2 s.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from spaceslew.cli.common import (
    DEFAULT_ANGLE_DEG,
    add_command,
    add_discretisation_options,
    add_duration_option,
    add_json_option,
    add_plant_option,
    add_quiet_option,
    add_run_limit_options,
    add_spacecraft_option,
    craft_from_args,
    finite_float,
    output_dir,
    print_json,
    refuse_segments_without_mujoco,
    run_limits,
    slew_angle,
    staged_output,
)
from spaceslew.control.registry import law_names
from spaceslew.control.smooth import TANH_UNITS
from spaceslew.errors import ParameterError
from spaceslew.io.settings_file import load_settings
from spaceslew.sim.scenario import FIG3_SETTINGS, PLANTS, Scenario

if TYPE_CHECKING:
    from spaceslew.sim.results import SlewResult

#: Smooth-law flags, named as the settings (units: T1 s, phi in the tanh unit's rate unit).
SMOOTH_FLAGS = ("T1", "alpha", "beta", "phi", "tanh_unit")


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "slew", __doc__)
    add_spacecraft_option(parser)
    add_plant_option(parser, PLANTS, "mujoco")
    parser.add_argument(
        "--law",
        default="smooth",
        metavar="LAW",
        help=f"control law, one of: {', '.join(law_names())}, or a user law module:Class or "
        "path/to/file.py:Class (docs/evaluate.md) (default: %(default)s)",
    )
    add_motion_options(parser)
    add_smooth_options(parser, FIG3_SETTINGS)
    parser.add_argument(
        "--settings",
        metavar="FILE.toml",
        default=None,
        help="law settings from a TOML [settings] table, e.g. from `spaceslew tune`; "
        "flags given as well override them (default: none)",
    )
    add_discretisation_options(parser)
    add_duration_option(parser)
    add_run_limit_options(parser)
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help="the run's directory: result.npz, summary.json and manifest.json (with --rerun "
        "replay.rrd), replaced whole once the run completes (default: nothing written)",
    )
    add_json_option(parser)
    parser.add_argument(
        "--rerun", action="store_true", help="also write DIR/replay.rrd (needs --out)"
    )
    add_quiet_option(parser)
    parser.set_defaults(func=run_command)


def add_motion_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("initial condition and target (degrees)")
    group.add_argument(
        "--angle",
        type=slew_angle,
        default=None,
        metavar="DEG",
        help=f"rest-to-rest slew in deg, non-zero, e0 = -DEG (default: {DEFAULT_ANGLE_DEG:g} "
        "unless --initial-error is given)",
    )
    group.add_argument(
        "--initial-error",
        type=finite_float,
        default=None,
        metavar="DEG",
        help="initial tracking error e0 = theta0 - target0 in deg; excludes --angle "
        "(default: -angle)",
    )
    group.add_argument(
        "--initial-error-rate",
        type=finite_float,
        default=0.0,
        metavar="DEG/S",
        help="initial error rate e_dot0 in deg/s (default: %(default)s)",
    )
    group.add_argument(
        "--target-accel",
        type=finite_float,
        default=0.0,
        metavar="DEG/S2",
        help="constant target acceleration in deg/s^2 (default: %(default)s, a fixed target)",
    )


def add_smooth_options(parser: argparse.ArgumentParser, defaults: Mapping[str, Any]) -> None:
    """The smooth law's flags; ``defaults`` are the settings used when a flag is absent."""
    group = parser.add_argument_group("smooth-law settings (paper eqs 11-22)")
    group.add_argument(
        "--T1",
        type=finite_float,
        default=None,
        metavar="S",
        help=f"rise time T1 of m(t) in s (default: {defaults['T1']:g})",
    )
    group.add_argument(
        "--alpha",
        type=finite_float,
        default=None,
        help=f"control smoothing in [0, 1), dimensionless (default: {defaults['alpha']:g})",
    )
    group.add_argument(
        "--beta",
        type=finite_float,
        default=None,
        help=f"switching-line smoothing in [0, 1), dimensionless (default: {defaults['beta']:g})",
    )
    group.add_argument(
        "--phi",
        type=finite_float,
        default=None,
        metavar="RATE",
        help="switching-line deadband, >= 0, in rad/s (deg/s with --tanh-unit deg) "
        f"(default: {defaults['phi']:g})",
    )
    group.add_argument(
        "--tanh-unit",
        choices=tuple(TANH_UNITS),
        default=None,
        help="unit of e, e_dot and s inside the tanh arguments; deg is the paper's Fig 3 "
        f"look (README 'The unit inside the tanh') (default: {defaults.get('tanh_unit', 'rad')})",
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
        **craft_from_args(args),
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

    refuse_segments_without_mujoco(args, args.plant)
    scenario = scenario_from_args(args)
    run_and_save(args, lambda: run(scenario, progress=not args.quiet))
    return 0


def check_output_flags(args: argparse.Namespace) -> None:
    """Refuse --rerun without --out before anything runs."""
    if args.rerun and not args.out:
        raise ParameterError("--rerun writes DIR/replay.rrd: give --out DIR too")


#: What a run writes into --out (beside manifest.json): an older run holding only these
#: may be replaced (sim.results' RESULT_FILE and SUMMARY_FILE, viz.recording's
#: REPLAY_FILE, named here so that --help imports neither).
RUN_FILES = ("result.npz", "summary.json", "replay.rrd")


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
    from spaceslew.sim.results import save_result

    save_result(result, directory)
    if with_replay:
        from spaceslew.viz.replay import REPLAY_FILE, write_replay

        write_replay(result, directory / REPLAY_FILE)  # dispatches two-body results


def report(result: SlewResult, as_json: bool) -> None:
    """The summary on stdout: JSON, or a table of every metric with its unit."""
    from spaceslew.cli.summary import summary_table

    summary = result.summary()
    summary.pop("metadata")
    if as_json:
        print_json(summary)
        return
    sys.stdout.write(summary_table(summary, result.metadata) + "\n")
