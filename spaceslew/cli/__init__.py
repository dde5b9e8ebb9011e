"""The ``spaceslew`` command line: thin parse -> build -> run -> save.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (args -> exit status).
:func:`main` imports only the module of the command it was given (``spaceslew --help``
lists the others from :data:`~spaceslew.cli.commands.COMMANDS` without importing them),
and each module keeps its heavy imports (SciPy, MuJoCo, dm_control, Matplotlib, rerun)
inside its ``run_command``: ``spaceslew --help`` and ``spaceslew COMMAND --help`` start
in about a tenth of a second (conventions: :mod:`spaceslew.cli.common`; timings:
``scripts/cli_startup.py``).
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

import spaceslew
from spaceslew.cli.commands import COMMANDS
from spaceslew.errors import ParameterError, SimulationError

#: Subcommand modules, in the order ``spaceslew --help`` lists them.
SUBCOMMANDS = tuple(COMMANDS)


class OneLineErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2,
    naming the subcommand given (``command``), also for what only the top-level parser
    sees (unrecognised arguments)."""

    command = ""

    def error(self, message: str) -> NoReturn:
        prog = f"{self.prog} {self.command}" if self.command else self.prog
        self.exit(2, f"{prog}: error: {message} (see --help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``spaceslew`` parser. With ``command`` (a name of :data:`SUBCOMMANDS`) only that
    subcommand's module is imported and registered in full, the others listed by their
    summary; without it, every subcommand in full."""
    parser = OneLineErrorParser(
        prog="spaceslew",
        description="Near-minimum-time, closed-loop slewing of flexible spacecraft "
        "(Byers, Vadali & Junkins, JGCD 13(1), 1990). `spaceslew COMMAND --help` "
        "describes each command.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {spaceslew.__version__}")
    parser.command = command or ""
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, summary in COMMANDS.items():
        if command is None or name == command:
            importlib.import_module(f"spaceslew.cli.{name}").register(subparsers)
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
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
    what = (
        "interrupted" if signum == signal.SIGINT else f"stopped by {signal.Signals(signum).name}"
    )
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


def command_of(argv: Sequence[str]) -> str:
    """The subcommand named in ``argv`` (its first word that is not an option), or ``""``
    when there is none (``spaceslew --help``, ``--version``, or a misspelt command)."""
    words = [word for word in argv if not word.startswith("-")]
    return words[0] if words and words[0] in COMMANDS else ""


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    with _stops_cleanly():
        parser = build_parser(command_of(argv))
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
    except (ArithmeticError, ValueError) as exc:  # numpy's LinAlgError is a ValueError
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
