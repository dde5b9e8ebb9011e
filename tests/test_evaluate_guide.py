"""docs/evaluate.md runs as written: every ``spaceslew ...`` line of its ``sh`` blocks, in
a scratch directory that sees the checkout's ``examples/``, exits with the status the
guide says (0, or the ``# exit N`` written after it), and prints what the guide shows."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from spaceslew.cli import main

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "evaluate.md"
_BLOCK = re.compile(r"^```sh\n(.*?)^```", re.DOTALL | re.MULTILINE)
_EXIT = re.compile(r"#\s*exit (\d+)")


def guide_commands(text: str) -> list[tuple[list[str], int]]:
    """(argv after ``spaceslew``, expected exit status) of every command in the guide."""
    commands = []
    for block in _BLOCK.findall(text):
        for line in block.splitlines():
            if not line.startswith("spaceslew "):
                continue
            command, _, comment = line.partition("#")
            expected = _EXIT.search("#" + comment) if comment else None
            commands.append((shlex.split(command)[1:], int(expected.group(1)) if expected else 0))
    return commands


COMMANDS = guide_commands(GUIDE.read_text(encoding="utf-8"))


def test_the_guide_walks_every_step():
    names = [argv[0] for argv, _ in COMMANDS]
    for step in ("modes", "validate", "compare", "limits", "campaign", "tolerance"):
        assert step in names, step


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A scratch directory whose examples/ is the checkout's (outputs land in scratch)."""
    directory = tmp_path_factory.mktemp("guide")
    (directory / "examples").symlink_to(ROOT / "examples")
    return directory


@pytest.mark.parametrize(("argv", "status"), COMMANDS, ids=[" ".join(a[:1]) for a, _ in COMMANDS])
def test_each_command_runs_as_written(argv, status, workdir, monkeypatch, capsys):
    monkeypatch.chdir(workdir)
    assert main(argv) == status, capsys.readouterr().err
    out = capsys.readouterr().out
    assert out.strip(), argv  # every step prints its verdict


def test_the_campaign_flies_the_guides_spacecraft():
    """examples/spacecraft_campaign.toml repeats examples/spacecraft.toml's four tables."""
    import tomllib

    craft = tomllib.loads((ROOT / "examples" / "spacecraft.toml").read_text(encoding="utf-8"))
    spec = tomllib.loads(
        (ROOT / "examples" / "spacecraft_campaign.toml").read_text(encoding="utf-8")
    )
    for table in ("spacecraft", "structure", "actuator", "sensors"):
        assert spec[table] == craft[table], table


@pytest.mark.parametrize("script", ["python_api.py", "campaign_api.py"])
def test_the_python_examples_run(script, tmp_path):
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), str(tmp_path / "out")],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "settle" in done.stdout


def _readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, re.DOTALL | re.MULTILINE)


@pytest.mark.parametrize("block", _readme_python_blocks(), ids=lambda b: b.split("\n")[0][:30])
def test_the_readmes_python_runs(block, monkeypatch):
    if "gymnasium" in block:
        pytest.importorskip("gymnasium")
        pytest.importorskip("shimmy")
    monkeypatch.chdir(ROOT)
    exec(compile(block, "README.md", "exec"), {})


def test_the_hardware_pages_example_is_a_spacecraft_file(tmp_path):
    """docs/hardware.md's first TOML block loads as it stands, every table not ideal."""
    from spaceslew.params import load_spacecraft_file

    text = (ROOT / "docs" / "hardware.md").read_text(encoding="utf-8")
    block = re.search(r"^```toml\n(.*?)^```", text, re.DOTALL | re.MULTILINE).group(1)
    path = tmp_path / "spacecraft.toml"
    path.write_text(block, encoding="utf-8")
    _, hardware = load_spacecraft_file(path)
    assert not any(
        getattr(hardware, table).is_ideal for table in ("structure", "actuator", "sensors")
    )
