"""docs/evaluate.md runs as written (scripts/check_guide.py): every ``spaceslew ...`` line
of its ``sh`` blocks, in a scratch directory that sees the checkout's ``examples/``, exits
with the status the guide says (0, or the ``# exit N`` written after it), and prints what
the guide shows. The suite runs the cheap steps; the whole studies (``SLOW_STEPS``) run in
the script, which CI runs after the suite (.ci/run)."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "check_guide.py"


def _load_script():
    spec = importlib.util.spec_from_file_location("check_guide", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["check_guide"] = module
    spec.loader.exec_module(module)
    return module


guide = _load_script()
COMMANDS = guide.guide_commands(guide.GUIDE.read_text(encoding="utf-8"))
CHEAP = [(argv, status) for argv, status in COMMANDS if argv[0] not in guide.SLOW_STEPS]


def test_the_guide_walks_every_step():
    names = [argv[0] for argv, _ in COMMANDS]
    for step in ("modes", "validate", "compare", "limits", "campaign", "tolerance"):
        assert step in names, step
    assert guide.SLOW_STEPS <= set(names), "a slow step the guide no longer has"


def test_the_script_fails_a_step_that_does_not_do_what_the_guide_says(tmp_path):
    workdir = guide.scratch_directory(tmp_path)
    assert guide.run_step(["modes", "--n-segments", "0"], 0, workdir).startswith("exit 2")
    assert guide.run_step(["modes"], 1, workdir).startswith("exit 0")


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return guide.scratch_directory(tmp_path_factory.mktemp("guide"))


@pytest.mark.parametrize(("argv", "status"), CHEAP, ids=[a[0] for a, _ in CHEAP])
def test_each_cheap_command_runs_as_written(argv, status, workdir):
    assert guide.run_step(argv, status, workdir) is None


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
