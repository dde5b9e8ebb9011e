"""The ``spaceslew`` command line: thin parse -> build -> run -> save.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (args -> exit status).
Every :class:`~spaceslew.errors.ParameterError` becomes one line on stderr and exit
status 2, as do argparse usage errors, unreadable or unwritable files, and inputs beyond
what the numerics can handle; a diverging simulation exits 1.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from spaceslew.errors import ParameterError, SimulationError

#: Subcommand modules, in the order ``spaceslew --help`` lists them.
SUBCOMMANDS = (
    "modes",
    "slew",
    "validate",
    "replay",
    "figures",
    "r2p2",
    "compare",
    "tune",
    "robustness",
    "campaign",
)


class OneLineErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(
        prog="spaceslew",
        description="Near-minimum-time, closed-loop slewing of flexible spacecraft.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"spaceslew.cli.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.func(args)
    except ParameterError as exc:
        print(f"spaceslew {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"spaceslew {args.command}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # stdout closed early (e.g. piped into head)
        return 0
    except OSError as exc:  # a file that cannot be read or written
        print(f"spaceslew {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        # Input that passed every check but is still outside what the numerics can do
        # (overflow, a singular design): one line, not a traceback. SPACESLEW_DEBUG=1
        # re-raises for a developer.
        if os.environ.get("SPACESLEW_DEBUG"):
            raise
        print(
            f"spaceslew {args.command}: error: input outside the numerically valid range "
            f"({type(exc).__name__}: {exc})",
            file=sys.stderr,
        )
        return 2
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
