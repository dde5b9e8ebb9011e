"""The ``spaceslew`` command line: thin parse -> build -> run -> save.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (args -> exit status).
Every :class:`~spaceslew.errors.ParameterError` becomes one line on stderr and exit
status 2, as do argparse usage errors, unreadable or unwritable files, and inputs beyond
what the numerics can handle; a diverging simulation exits 1, and so does any other
failure (one line; ``SPACESLEW_DEBUG=1`` shows the traceback). Ctrl-C exits 130 with one
line, SIGTERM and SIGHUP 128 + the signal's number, with temporaries removed and worker
processes stopped.
"""

from __future__ import annotations

import argparse
import importlib
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, NoReturn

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
    "limits",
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


#: Signals that stop a command: Ctrl-C (exit 130), SIGTERM and SIGHUP (128 + number).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def _stop(signum: int, frame: Any) -> None:
    """Leave now, cleanly: no exception to unwind (one raised in a signal handler can land
    where Python ignores it, e.g. a fork handler, and the command would go on).

    The temporaries being written are removed (:mod:`spaceslew.io.temporaries`), worker
    processes are killed (the kernel also signals them when their parent dies, on
    Linux: ``PR_SET_PDEATHSIG``), an output directory's lock goes with the process, and
    every ``--out`` holds the previous run or this one, whole.
    """
    from spaceslew.io.temporaries import remove_all

    for child in multiprocessing.active_children():
        child.kill()
    remove_all()
    what = "interrupted" if signum == signal.SIGINT else f"stopped by {signal.Signals(signum).name}"
    os.write(2, f"{_COMMAND[0]}: {what}\n".encode())
    os._exit(130 if signum == signal.SIGINT else 128 + signum)


#: The running command's name, for the stop line.
_COMMAND = ["spaceslew"]


@contextmanager
def _stops_cleanly() -> Iterator[None]:
    """:data:`STOP_SIGNALS` end the command through :func:`_stop` (handlers restored
    afterwards). Only the main thread may set handlers; elsewhere nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _stop) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def main(argv: Sequence[str] | None = None) -> int:
    with _stops_cleanly():
        parser = build_parser()
        args = parser.parse_args(argv)
        _COMMAND[0] = f"spaceslew {args.command}"
        return _run(_COMMAND[0], args)


def _run(command: str, args: argparse.Namespace) -> int:
    """``args.func(args)``, with every failure turned into one line and an exit status."""
    try:
        status: int = args.func(args)
    except ParameterError as exc:
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"{command}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # stdout closed early (e.g. piped into head)
        return 0
    except OSError as exc:  # a file that cannot be read or written
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        # Input that passed every check but is still outside what the numerics can do
        # (overflow, a singular design): one line, not a traceback. SPACESLEW_DEBUG=1
        # re-raises for a developer.
        if os.environ.get("SPACESLEW_DEBUG"):
            raise
        print(
            f"{command}: error: input outside the numerically valid range "
            f"({type(exc).__name__}: {exc})",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:  # a bug: still one line, never a traceback
        if os.environ.get("SPACESLEW_DEBUG"):
            raise
        print(
            f"{command}: internal error ({type(exc).__name__}: {exc}); "
            "SPACESLEW_DEBUG=1 shows the traceback",
            file=sys.stderr,
        )
        return 1
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
