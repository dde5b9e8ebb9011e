"""``spaceslew tune``: the smooth law's (T1, alpha, beta, phi) for the shortest settle time
with the residual elastic energy at most a bound (default 1e-3 x bang-bang's).

Searched on the modal plant (a seeded Sobol sample, then Nelder-Mead from the best
points, in parallel), confirmed on MuJoCo; the settings are printed and written to
``--out FILE.toml``, which ``spaceslew slew --law smooth --settings FILE`` reads.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from spaceslew.cli.common import (
    DEFAULT_ANGLE_DEG,
    add_discretisation_options,
    add_parallel_options,
    add_spacecraft_option,
    finite_float,
    non_negative_int,
    output_file,
    positive_int,
    print_json,
    slew_angle,
    spacecraft_from_args,
)
from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.sim.scenario import PLANTS, rest_to_rest

DEFAULT_OUT = "tuned_smooth.toml"


def register(subparsers: Any) -> None:
    from spaceslew.studies import tune

    parser = subparsers.add_parser(
        "tune",
        help="tune the smooth law: shortest settle time under an energy bound",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--angle", type=slew_angle, default=DEFAULT_ANGLE_DEG, metavar="DEG")
    add_spacecraft_option(parser)
    parser.add_argument(
        "--bound-factor",
        type=finite_float,
        default=tune.DEFAULT_BOUND_FACTOR,
        help="residual energy bound as a fraction of bang-bang's",
    )
    parser.add_argument("--samples", type=positive_int, default=tune.DEFAULT_SAMPLES)
    parser.add_argument(
        "--starts", type=int, default=tune.DEFAULT_STARTS, help="Nelder-Mead starts (0: none)"
    )
    parser.add_argument("--max-evals", type=positive_int, default=tune.DEFAULT_MAX_EVALS)
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--search-plant", choices=PLANTS, default="modal")
    parser.add_argument(
        "--confirm-plant",
        choices=(*PLANTS, "none"),
        default="mujoco",
        help="plant the winner is confirmed on",
    )
    add_discretisation_options(parser)
    add_parallel_options(parser)
    parser.add_argument("--out", type=output_file, metavar="FILE.toml", default=DEFAULT_OUT)
    parser.add_argument("--json", action="store_true", help="print the outcome as JSON")
    parser.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    from spaceslew.io.settings_file import settings_toml
    from spaceslew.studies.tune import tune

    if args.starts < 0:
        raise ParameterError(f"--starts must be >= 0, got {args.starts}")
    base = rest_to_rest(
        args.angle,
        spacecraft=spacecraft_from_args(args),
        plant=args.search_plant,
        n_segments=args.n_segments,
        control_dt=args.control_dt,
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
