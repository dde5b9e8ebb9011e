"""Argument types, the options shared by several subcommands, and the help conventions.

Help conventions (every subcommand follows them; ``tests/test_cli_help.py`` checks them):

* every option has a help line that gives its unit and says its default exactly once,
  written into the help text itself (``(default: %(default)s)`` or words for a computed
  default); no ``ArgumentDefaultsHelpFormatter``;
* the description is the module docstring as plain text (:func:`plain`);
* a subcommand is an entry of :data:`spaceslew.cli.commands.COMMANDS` (name, summary)
  and a module ``spaceslew/cli/NAME.py`` whose ``register(subparsers)`` calls
  :func:`add_command`; only the module of the command given is imported;
* a subcommand module imports at its top only the standard library, this module and
  library modules that import no heavy package (no SciPy, MuJoCo, dm_control,
  Matplotlib, rerun): its work's imports go inside its ``run_command``, so that
  ``spaceslew --help`` and every ``spaceslew COMMAND --help`` start fast.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Iterable, Sequence
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import Any

from spaceslew.cli.commands import COMMANDS
from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.errors import ParameterError
from spaceslew.models.segments import DEFAULT_N_SEGMENTS, MAX_N_SEGMENTS
from spaceslew.params import Hardware, SpacecraftParams, load_spacecraft_file

#: deg, the rest-to-rest slew of the paper's Figs 3 and 4: the commands' default angle.
DEFAULT_ANGLE_DEG = 15.0


# --- help text -------------------------------------------------------------------------------

_ROLE = re.compile(r":[a-z]+:`~?(?:[\w.]+\.)?([^`]+)`")


def plain(doc: str | None) -> str:
    """A docstring as terminal text: reST roles and double backquotes removed."""
    text = _ROLE.sub(r"\1", doc or "")
    return text.replace("``", "").strip()


def add_command(subparsers: Any, name: str, doc: str | None) -> Any:
    """The parser of subcommand ``name``: its summary from
    :data:`~spaceslew.cli.commands.COMMANDS`, ``doc`` (the module docstring) as plain text."""
    return subparsers.add_parser(
        name,
        help=COMMANDS[name],
        description=plain(doc),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


# --- argument types --------------------------------------------------------------------------


def finite_float(text: str) -> float:
    """argparse type: a finite float (``nan``/``inf`` are refused with exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite float > 0 (periods, durations)."""
    value = finite_float(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def slew_angle(text: str) -> float:
    """argparse type: a finite, non-zero slew angle in degrees."""
    value = finite_float(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError("expected a non-zero slew angle in degrees, got 0")
    return value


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
    """argparse type: an integer >= 0 (random seeds, counts that may be zero)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def segment_count(text: str) -> int:
    """argparse type: MuJoCo segments per appendage, 1 to :data:`MAX_N_SEGMENTS`."""
    value = positive_int(text)
    if value > MAX_N_SEGMENTS:
        raise argparse.ArgumentTypeError(f"expected an integer <= {MAX_N_SEGMENTS}, got {value}")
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


# --- shared options --------------------------------------------------------------------------


def add_spacecraft_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--spacecraft",
        metavar="FILE.toml",
        default=None,
        help="the spacecraft, SI units: a [spacecraft] table, and optionally [structure] "
        "(damping), [actuator] (the wheel) and [sensors] tables, docs/hardware.md (default: "
        "the project's spacecraft, README 'What it does', with the paper's ideal hardware)",
    )


def add_angle_option(parser: Any, what: str = "rest-to-rest slew angle") -> None:
    """``--angle DEG``: non-zero, as in every subcommand that slews rest to rest."""
    parser.add_argument(
        "--angle",
        type=slew_angle,
        default=DEFAULT_ANGLE_DEG,
        metavar="DEG",
        help=f"{what} in deg, non-zero (default: %(default)s)",
    )


def add_plant_option(
    parser: Any, choices: Sequence[str], default: str, what: str = "plant to run on"
) -> None:
    parser.add_argument(
        "--plant",
        choices=choices,
        default=default,
        help=f"{what}: {', '.join(choices)} (default: %(default)s)",
    )


def add_n_segments_option(parser: Any, default: int = DEFAULT_N_SEGMENTS) -> None:
    """``--n-segments N``: MuJoCo segments per appendage (None in args: the default)."""
    parser.add_argument(
        "--n-segments",
        type=segment_count,
        default=None,
        metavar="N",
        help=f"MuJoCo segments per appendage, 1 to {MAX_N_SEGMENTS}; MuJoCo plant only "
        f"(default: {default}, the canonical model's)",
    )


def add_control_dt_option(parser: Any) -> None:
    parser.add_argument(
        "--control-dt",
        type=positive_float,
        default=DEFAULT_CONTROL_DT,
        metavar="S",
        help="control period in s, zero-order hold between samples (default: %(default)s)",
    )


def add_discretisation_options(parser: argparse.ArgumentParser) -> None:
    """``--n-segments`` (MuJoCo segments per appendage) and ``--control-dt`` (s)."""
    add_n_segments_option(parser)
    add_control_dt_option(parser)


def add_duration_option(parser: Any, default: str = "2.5 t_rigid + 5 s") -> None:
    parser.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        metavar="S",
        help=f"simulated run length in s (default: {default}, t_rigid the rigid-body "
        "minimum time, eq 10)",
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
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="worker processes (default: one per core, at most one per run)",
    )
    add_quiet_option(parser)


def add_study_out_option(parser: Any, files: Sequence[str]) -> None:
    """``--out DIR``: a study's directory holding ``files`` and manifest.json, written
    through :func:`staged_output` (replaced whole once the study completes)."""
    parser.add_argument(
        "--out",
        type=output_dir,
        metavar="DIR",
        default=None,
        help=f"the study's directory: {', '.join(files)} and manifest.json, replaced whole "
        "once the study completes (default: nothing written)",
    )


def add_quiet_option(parser: Any) -> None:
    parser.add_argument(
        "--quiet",
        action="store_true",
        help="no progress bar on stderr (a bar shows only for work longer than 2 s)",
    )


def add_json_option(parser: Any, what: str = "the summary") -> None:
    parser.add_argument("--json", action="store_true", help=f"print {what} as one JSON document")


def add_tuned_option(parser: Any) -> None:
    parser.add_argument(
        "--tuned",
        metavar="FILE.toml",
        default=None,
        help="settings of the smooth-tuned row, from `spaceslew tune --out` (default: the "
        "built-in tuned settings)",
    )


# --- checks shared by the subcommands --------------------------------------------------------


def refuse_segments_without_mujoco(args: argparse.Namespace, *plants: str) -> None:
    """``--n-segments`` sets the MuJoCo model: refused when no plant of the command is
    MuJoCo (it would be ignored)."""
    from spaceslew.sim.plant_registry import refuse_unused_options

    segments = {"n_segments": getattr(args, "n_segments", None)}
    refuse_unused_options(plants, segments, "--n-segments")


def spacecraft_from_args(args: argparse.Namespace, uses: tuple[str, ...] = ()) -> SpacecraftParams:
    """The ``--spacecraft`` file's spacecraft, for a command that flies none of its
    hardware tables but those named in ``uses``: a file that sets another is refused
    (it would be ignored)."""
    spacecraft, hardware = load_spacecraft_file(args.spacecraft)
    ignored = [
        f"[{name}]"
        for name in Hardware.TABLES
        if name not in uses and not getattr(hardware, name).is_ideal
    ]
    if ignored:
        used = ", ".join(f"[{name}]" for name in ("spacecraft", *uses))
        raise ParameterError(
            f"--spacecraft {args.spacecraft}: this command uses only {used}, but the file "
            f"sets {', '.join(ignored)}"
        )
    return spacecraft


def hardware_heading(hardware: Hardware) -> str:
    """``"hardware: ...\n"`` naming the parts that are not ideal, or ``""``: the line a
    study's text output adds under its heading."""
    from spaceslew.params.hardware import describe_hardware

    described = describe_hardware(hardware.to_dict())
    return "" if described == "ideal" else f"hardware: {described}\n"


def craft_from_args(args: argparse.Namespace) -> dict[str, SpacecraftParams | Hardware]:
    """``{"spacecraft": ..., "hardware": ...}`` of the ``--spacecraft`` file, as Scenario
    keywords."""
    spacecraft, hardware = load_spacecraft_file(args.spacecraft)
    return {"spacecraft": spacecraft, "hardware": hardware}


def user_law_entries(labels: Sequence[str] | None) -> list[Any]:
    """The compare entries (:class:`spaceslew.studies.compare.Entry`) of the user laws
    (``module:Class`` or ``path/to/file.py:Class``, :mod:`spaceslew.control.user_law`)
    among ``labels``, each labelled by its law's name, with no settings (its defaults)."""
    from spaceslew.control.user_law import is_user_law, user_law_label
    from spaceslew.studies.compare import Entry

    return [Entry(user_law_label(spec), spec) for spec in labels or () if is_user_law(spec)]


def registered_labels(labels: Sequence[str] | None) -> list[str] | None:
    """``labels`` without the user laws (``None`` stays ``None``: every row)."""
    from spaceslew.control.user_law import is_user_law

    return None if labels is None else [label for label in labels if not is_user_law(label)]


def print_json(document: Any) -> None:
    """One JSON document on stdout (NaN is refused: JSON has no NaN)."""
    try:
        text = json.dumps(document, allow_nan=False)
    except ValueError as exc:
        raise ParameterError(f"result is not JSON-serialisable: {exc}") from None
    sys.stdout.write(text + "\n")


def add_rows_option(parser: Any, always: str) -> None:
    """``--laws LABEL ...``: a table's rows by its law column, or user laws; ``always``
    says which reference row runs regardless."""
    parser.add_argument(
        "--laws",
        nargs="+",
        metavar="LABEL",
        default=None,
        help="only these rows, by the table's law column, or a user law module:Class or "
        f"path/to/file.py:Class (docs/evaluate.md); {always} always runs; an unknown "
        "label lists the rows (default: every row)",
    )
