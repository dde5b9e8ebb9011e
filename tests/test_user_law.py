"""A user's own law (``--law module:Class`` or ``path.py:Class``): it flies exactly as the
registered law it wraps, meets the laws' contract or is refused in one line, and runs in
every command that takes a law, campaigns included."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from spaceslew.cli import main
from spaceslew.control.registry import build_controller, law_entry
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.campaign import run_campaign
from spaceslew.studies.campaign_spec import spec_from_document

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = f"{ROOT / 'examples' / 'my_law.py'}:PD"
#: The smooth law, loaded as a user law: the same class the registry builds.
SMOOTH_AS_USER = "spaceslew.control.smooth:SmoothSlew"


def test_a_registered_class_loaded_as_a_user_law_flies_bit_identically():
    """The user-law path adds checks, not arithmetic: the smooth law through it gives the
    registered smooth law's series to the bit."""
    base = rest_to_rest(15.0, plant="modal", settings=dict(FIG3_SETTINGS), duration=3.0)
    registered = run(base)
    user = run(base.with_(law=SMOOTH_AS_USER))
    for name, series in registered.series.items():
        assert np.array_equal(series, user.series[name]), name
    assert user.metadata["controller_settings"]["user_law"] == SMOOTH_AS_USER


def test_the_example_pd_law_settles_within_the_torque_limit():
    result = run(rest_to_rest(15.0, plant="modal", law=EXAMPLE, settings={}))
    metrics = result.metrics()
    u0 = DEFAULT_SPACECRAFT.max_torque
    assert metrics["settle_time"] is not None
    assert abs(result.series["error"][-1]) < np.radians(0.05)
    assert u0 * 0.99 < metrics["peak_torque"] <= u0  # it saturates, and never beyond u0


def test_settings_are_the_constructor_keywords():
    entry = law_entry(EXAMPLE, {"bandwidth": 2.0})
    assert entry.settings == {"bandwidth", "damping_ratio"} and entry.batch == "looped"
    law = build_controller(EXAMPLE, DEFAULT_SPACECRAFT, {"bandwidth": 2.0})
    assert law.settings()["bandwidth"] == 2.0
    with pytest.raises(ParameterError, match="takes no setting"):
        law_entry(EXAMPLE, {"gain": 1.0})


def _law_file(tmp_path: Path, body: str, name: str = "law.py") -> str:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body), encoding="utf-8")
    return f"{path}:Law"


HEADER = """
    class Law:
        name = "{name}"
        needs_modal_state = {modal}
        def __init__(self, inertia, max_torque, gain=1.0):
            self.u0, self.gain = max_torque, gain
        def plan(self, t0, measurement, target):
            pass
        def settings(self):
            return {{}}
"""

BROKEN = {
    "beyond u0": (
        "{header}        def __call__(self, t, m): return -2.0 * self.u0 * m.angle",
        "within",
    ),
    "not finite": ("{header}        def __call__(self, t, m): return float('nan')", "finite"),
    "reads the modes undeclared": (
        "{header}        def __call__(self, t, m): return -m.eta[1]",
        "sees only the hub",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_law_that_breaks_the_contract_is_refused_before_it_flies(tmp_path, case):
    body, message = BROKEN[case]
    header = HEADER.format(name="mine", modal=False)
    spec = _law_file(tmp_path, body.format(header=header))
    with pytest.raises(ParameterError, match=message):
        build_controller(spec, DEFAULT_SPACECRAFT)


def test_a_law_reading_the_modes_must_say_so_in_its_name(tmp_path):
    body = HEADER.format(name="mine", modal=True) + "        def __call__(self, t, m): return 0.0"
    with pytest.raises(ParameterError, match="says so in its name"):
        build_controller(_law_file(tmp_path, body), DEFAULT_SPACECRAFT)
    body = (
        HEADER.format(name="mine-modal", modal=True)
        + "        def __call__(self, t, m): return 0.0"
    )
    assert build_controller(
        _law_file(tmp_path, body, "ok.py"), DEFAULT_SPACECRAFT
    ).needs_modal_state


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("no_such_file.py:Law", "no file"),
        ("no_such_module_xyz:Law", "cannot import"),
        (f"{ROOT / 'examples' / 'my_law.py'}:Missing", "has no class"),
        ("spaceslew.control.base:Target", "must take inertia and max_torque"),
    ],
)
def test_a_law_that_cannot_be_loaded_is_one_line(spec, message):
    with pytest.raises(ParameterError, match=message):
        law_entry(spec)


def test_slew_refuses_a_bad_user_law_in_one_line_with_exit_2(tmp_path, capsys):
    body = HEADER.format(name="mine", modal=False) + "        def __call__(self, t, m): return 1e9"
    status = main(["slew", "--plant", "modal", "--law", _law_file(tmp_path, body), "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and err.startswith("spaceslew slew: error:")


def test_compare_prints_the_user_law_row(capsys):
    status = main(["compare", "--plant", "modal", "--law", EXAMPLE, "--quiet", "--workers", "1"])
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert status == 0
    assert [row[0] for row in rows if row and row[0] in ("bang-bang", "pd")] == ["bang-bang", "pd"]


def test_a_campaign_flies_a_user_law_as_the_single_run_path(tmp_path):
    """A user law runs a batch looped; its campaign rows are its single runs."""
    document = {
        "campaign": {"samples": 3, "seed": 1, "plant": "modal", "law": EXAMPLE, "chunk": 2},
        "dispersions": {"flexural_rigidity": {"kind": "uniform", "relative": 0.2}},
    }
    spec = spec_from_document(document)
    run_campaign(spec, tmp_path / "out", progress=False)
    runs = pd.read_parquet(tmp_path / "out" / "runs.parquet")
    assert list(runs["law"]) == [EXAMPLE] * 3 and (runs["status"] == "ok").all()
    from spaceslew.studies.campaign import campaign_duration

    alone = run(spec.scenario(2, EXAMPLE, campaign_duration(spec))).metrics()
    for key in ("settle_time", "max_elastic_energy", "peak_torque"):
        assert runs.iloc[2][key] == pytest.approx(alone[key], rel=1e-9), key


def test_robustness_flies_the_user_law(capsys):
    argv = ["--plant", "modal", "--laws", EXAMPLE, "--samples", "2", "--quiet", "--workers", "1"]
    assert main(["robustness", *argv]) == 0
    assert any(line.startswith("pd ") for line in capsys.readouterr().out.splitlines())
