"""Argument types and options shared by several subcommands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams, load_spacecraft


def finite_float(text: str) -> float:
    """argparse type: a finite float (``nan``/``inf`` are refused with exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def slew_angle(text: str) -> float:
    """argparse type: a finite, non-zero slew angle in degrees."""
    value = finite_float(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError("expected a non-zero slew angle in degrees, got 0")
    return value


#: deg, the rest-to-rest slew of the paper's Figs 3 and 4: the commands' default angle.
DEFAULT_ANGLE_DEG = 15.0


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0 (random seeds)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def _blocking_file(path: Path) -> Path | None:
    """The first existing non-directory among ``path``'s parents (it blocks mkdir)."""
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def output_dir(text: str) -> Path:
    """argparse type: a directory to write into (created later if absent)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file; expected a directory")
    blocker = _blocking_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {str(blocker)!r} is a file")
    return path


def output_file(text: str) -> Path:
    """argparse type: a file to write (its directory created later if absent)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory; expected a file name")
    blocker = _blocking_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {str(blocker)!r} is a file")
    return path


def add_spacecraft_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--spacecraft",
        metavar="FILE.toml",
        default=None,
        help="spacecraft parameters ([spacecraft] table); default: the project's default",
    )


def add_discretisation_options(parser: argparse.ArgumentParser) -> None:
    """``--n-segments`` (MuJoCo segments per appendage) and ``--control-dt`` (s)."""
    from spaceslew.control.base import DEFAULT_CONTROL_DT

    parser.add_argument(
        "--n-segments",
        type=positive_int,
        default=None,
        help="MuJoCo segments per appendage (default: the model's)",
    )
    parser.add_argument(
        "--control-dt",
        type=finite_float,
        default=DEFAULT_CONTROL_DT,
        metavar="S",
        help="control period in s (zero-order hold)",
    )


def add_run_limit_options(parser: argparse.ArgumentParser, unstable: bool = True) -> None:
    """``--force`` (past the wall-time estimate) and, if ``unstable``, ``--allow-unstable``."""
    from spaceslew.sim.cost import MAX_ESTIMATED_WALL_S

    group = parser.add_argument_group("refusals that may be overridden")
    group.add_argument(
        "--force",
        action="store_true",
        help=f"run even if the estimated wall time is above {MAX_ESTIMATED_WALL_S / 60:g} min "
        "(the cap on physics steps still holds)",
    )
    if not unstable:
        return
    group.add_argument(
        "--allow-unstable",
        action="store_true",
        help="run a law even if its sampled form is unstable at --control-dt "
        "(its max_stable_step() is shorter)",
    )


def run_limits(args: argparse.Namespace) -> dict[str, bool]:
    """The Scenario fields of :func:`add_run_limit_options`' flags."""
    return {"force": args.force, "allow_unstable": args.allow_unstable}


def staged_output(out: Path | None, replaceable: Iterable[str]) -> AbstractContextManager[Any]:
    """``--out DIR`` as one unit (:func:`spaceslew.io.run_dir.run_directory`): locked and
    probed now, replaced whole when the block completes; ``None`` without ``--out``."""
    if out is None:
        return nullcontext(None)
    from spaceslew.io.run_dir import run_directory

    return run_directory(out, replaceable)


def add_parallel_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` (processes; default: the machine's cores) and ``--quiet``."""
    parser.add_argument("--workers", type=positive_int, default=None, help="default: cores")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def spacecraft_from_args(args: argparse.Namespace) -> SpacecraftParams:
    return load_spacecraft(args.spacecraft)


def print_json(document: Any) -> None:
    """One JSON document on stdout (NaN is refused: JSON has no NaN)."""
    try:
        text = json.dumps(document, allow_nan=False)
    except ValueError as exc:
        raise ParameterError(f"result is not JSON-serialisable: {exc}") from None
    sys.stdout.write(text + "\n")
