"""``spaceslew tune``: the smooth law's (T1, alpha, beta, phi) for the shortest settle time
with the residual elastic energy at most a bound (default 1e-3 x bang-bang's).

Searched on the modal plant by default (a seeded Sobol sample, then Nelder-Mead from the
best points, the searches side by side: the sample and every step's trial points run as
batches), then confirmed on MuJoCo against MuJoCo's own bang-bang; `spaceslew slew`
defaults to MuJoCo. The settings are printed and written to --out FILE.toml, which
`spaceslew slew --law smooth --settings FILE` reads.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    add_angle_option,
    add_command,
    add_discretisation_options,
    add_json_option,
    add_parallel_options,
    add_run_limit_options,
    add_spacecraft_option,
    craft_from_args,
    finite_float,
    non_negative_int,
    output_file,
    positive_int,
    print_json,
    refuse_segments_without_mujoco,
)
from spaceslew.io.atomic import staged_file
from spaceslew.sim.scenario import PLANTS, rest_to_rest
from spaceslew.studies import defaults

DEFAULT_OUT = "tuned_smooth.toml"


def register(subparsers: Any) -> None:
    parser = add_command(subparsers, "tune", __doc__)
    add_angle_option(parser)
    add_spacecraft_option(parser)
    parser.add_argument(
        "--bound-factor",
        type=finite_float,
        default=defaults.TUNE_BOUND_FACTOR,
        metavar="X",
        help="residual-energy bound as a fraction of bang-bang's, dimensionless "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--samples",
        type=positive_int,
        default=defaults.TUNE_SAMPLES,
        metavar="N",
        help="Sobol points of the first stage, best a power of 2 (default: %(default)s)",
    )
    parser.add_argument(
        "--starts",
        type=non_negative_int,
        default=defaults.TUNE_STARTS,
        metavar="N",
        help="Nelder-Mead starts from the best points, 0 for none (default: %(default)s)",
    )
    parser.add_argument(
        "--max-evals",
        type=positive_int,
        default=defaults.TUNE_MAX_EVALS,
        metavar="N",
        help="runs per Nelder-Mead start at most (default: %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=non_negative_int,
        default=0,
        help="seed of the Sobol sample, an integer >= 0 (default: %(default)s)",
    )
    parser.add_argument(
        "--search-plant",
        choices=PLANTS,
        default="modal",
        help=f"plant the search runs on: {', '.join(PLANTS)} (default: %(default)s)",
    )
    parser.add_argument(
        "--confirm-plant",
        choices=(*PLANTS, "none"),
        default="mujoco",
        help="plant the winner is confirmed on, none to skip (default: %(default)s)",
    )
    add_discretisation_options(parser)
    add_run_limit_options(parser, unstable=False)
    add_parallel_options(parser)
    parser.add_argument(
        "--out",
        type=output_file,
        metavar="FILE.toml",
        default=DEFAULT_OUT,
        help="settings file to write, read by `spaceslew slew --settings` (default: %(default)s)",
    )
    add_json_option(parser, "the outcome")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.io.settings_file import settings_toml
    from spaceslew.studies.tune import tune

    refuse_segments_without_mujoco(args, args.search_plant, args.confirm_plant)
    base = rest_to_rest(
        args.angle,
        **craft_from_args(args),
        plant=args.search_plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
        force=args.force,
    )
    out = Path(args.out)
    with staged_file(out) as temporary:  # probes --out before the search
        result = tune(
            base,
            bound_factor=args.bound_factor,
            samples=args.samples,
            starts=args.starts,
            max_evals=args.max_evals,
            seed=args.seed,
            workers=args.workers,
            confirm_plant=None if args.confirm_plant == "none" else args.confirm_plant,
            progress=not args.quiet,
        )
        text = settings_toml("smooth", result.settings) + _verdict(result) + "\n"
        temporary.write_text(text, encoding="utf-8")
    if args.json:
        print_json(result.as_dict() | {"out": str(out)})
        return 0
    sys.stdout.write(text + f"# written to {out}\n")
    return 0


def _verdict(result: Any) -> str:
    lines = [_line(result.winner.metrics, result.bound, result.reference, "search plant")]
    confirmation = result.confirmation
    if confirmation is not None:
        lines.append(
            _line(
                confirmation["winner"],
                confirmation["bound"],
                confirmation["bang_bang"],
                f"{confirmation['plant']} (confirmation)",
            )
        )
    return "\n".join(lines)


def _line(metrics: Any, bound: float, reference: Any, where: str) -> str:
    settle, energy = metrics["settle_time"], metrics["residual_elastic_energy"]
    if settle is None:
        return f"# {where}: never settled (bound {bound:.3g} J)"
    ok = energy is not None and energy <= bound
    bang = reference["settle_time"]
    bang_text = "never settles" if bang is None else f"{bang:.3f} s"
    return (
        f"# {where}: settle {settle:.3f} s = {settle / metrics['t_rigid']:.2f} t_rigid "
        f"(bang-bang {bang_text}); residual energy {energy:.3g} J "
        f"{'<=' if ok else '>'} bound {bound:.3g} J"
    )
