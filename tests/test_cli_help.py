"""The command line's first contact: fast imports, help conventions, --version."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

import spaceslew
from spaceslew.cli import SUBCOMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]
#: Packages that building the parser must not import (each costs 0.1-1 s at start-up).
HEAVY = ("scipy", "mujoco", "dm_control", "matplotlib", "rerun", "pandas", "pyarrow", "tqdm")


def test_building_the_parser_imports_no_heavy_package():
    """Every subcommand module keeps SciPy, MuJoCo, dm_control, Matplotlib and rerun out of
    its top-level imports: `spaceslew --help` and `spaceslew COMMAND --help` stay fast."""
    code = (
        "import sys, json; from spaceslew.cli import build_parser; build_parser(); "
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert json.loads(done.stdout) == []


def test_top_level_help_imports_no_subcommand_module():
    """`spaceslew --help` and `--version` list the commands from their table alone."""
    code = (
        "import sys; from spaceslew.cli import build_parser, command_of; "
        "build_parser(command_of(['--help'])); "
        "print(sorted(m for m in sys.modules if m.startswith(('spaceslew.cli.', 'numpy'))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert done.stdout.strip() == "['spaceslew.cli.commands']"


def test_the_command_is_found_among_the_options():
    from spaceslew.cli import command_of

    assert command_of(["--help"]) == "" and command_of(["teleport"]) == ""
    assert command_of(["slew", "--angle", "5"]) == "slew"
    assert command_of(["-h", "compare"]) == "compare"


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_every_option_has_a_help_line_stating_its_default_once(name):
    parser = _subparsers()[name]
    for action in _options(parser):
        text = (action.help or "") % {"default": action.default, "prog": parser.prog}
        assert text, f"{name} {action.dest}: no help"
        if isinstance(action, argparse._StoreTrueAction):
            assert "default" not in text, f"{name} {action.dest}: a flag states no default"
        elif action.required or not action.option_strings:
            assert "required" in text, f"{name} {action.dest}: say it is required"
        else:
            assert text.count("default") == 1, f"{name} {action.dest}: {text!r}"
        assert "None" not in text, f"{name} {action.dest}: {text!r}"


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_help_shows_no_restructuredtext_markup(name):
    text = _subparsers()[name].format_help()
    for markup in ("``", ":func:", ":class:", ":mod:", ":data:", ":meth:"):
        assert markup not in text, f"{name} --help shows {markup!r}"


def test_version_prints_the_package_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"spaceslew {spaceslew.__version__}"


def test_segment_limit_is_stated_and_enforced_in_every_command_that_takes_it(capsys):
    from spaceslew.models.segments import MAX_N_SEGMENTS

    for name, parser in _subparsers().items():
        for action in _options(parser):
            if "--n-segments" in action.option_strings:
                assert f"1 to {MAX_N_SEGMENTS}" in action.help, name
                with pytest.raises(SystemExit):
                    parser.parse_args(["--n-segments", str(MAX_N_SEGMENTS + 1)])
    assert f"<= {MAX_N_SEGMENTS}" in capsys.readouterr().err
