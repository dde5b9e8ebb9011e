"""A property of the whole input space (hypothesis): every spacecraft file and command line
either runs or is refused with exit status 2 and one line on stderr, never a traceback,
a crash or a silently non-finite result.

Spacecraft values are drawn log-uniformly over 1e-15 ... 1e20 in SI units (far beyond
``PARAM_RANGE`` on both sides), with zero, negative and non-finite values mixed in; runs
are kept short (``--duration`` <= 3 s on the modal plant; MuJoCo at <= 4 segments for
at most 0.5 s) so that the accepted ones stay cheap.
"""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spaceslew.cli import main
from spaceslew.control.registry import law_names
from spaceslew.params import SpacecraftParams

FIELDS = [name for name in SpacecraftParams.__dataclass_fields__ if name != "n_appendages"]

magnitude = st.floats(-15.0, 20.0).map(lambda e: 10.0**e)
plausible = st.floats(-2.0, 3.0).map(lambda e: 10.0**e)  # most draws: a spacecraft that runs
value = st.one_of(
    plausible,
    plausible,
    plausible,
    magnitude,
    magnitude.map(lambda v: -v),
    st.sampled_from([0.0, math.inf, -math.inf, math.nan]),
)
spacecraft = st.fixed_dictionaries(
    {},
    optional={
        **{name: value for name in FIELDS},
        "n_appendages": st.one_of(st.integers(1, 8), st.integers(-3, 2000)),
    },
)


OUTCOMES: list[int] = []


def toml_number(v: float | int) -> str:
    if isinstance(v, int):
        return str(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(v)


def one_run(tmp_path, capsys, table: dict, argv: list[str]) -> None:
    path = tmp_path / "craft.toml"
    body = "\n".join(f"{key} = {toml_number(v)}" for key, v in table.items())
    path.write_text(f"[spacecraft]\n{body}\n", encoding="utf-8")
    try:
        status = main(["slew", "--spacecraft", str(path), "--json", *argv])
    except SystemExit as stop:  # argparse's usage errors
        status = stop.code
    captured = capsys.readouterr()
    assert status in (0, 2), captured.err
    OUTCOMES.append(status)
    if status == 2:
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
        return
    summary = json.loads(captured.out)  # JSON has no NaN: finite numbers only
    assert math.isfinite(summary["final_error_deg"])


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    table=spacecraft,
    angle=st.floats(-720.0, 720.0),
    control_dt=st.floats(-4.0, 1.0).map(lambda e: 10.0**e),
    duration=st.floats(0.01, 3.0),
    law=st.sampled_from(sorted(law_names())),
)
def test_every_modal_slew_runs_or_is_refused_in_one_line(
    tmp_path, capsys, table, angle, control_dt, duration, law
):
    argv = ["--plant", "modal", "--law", law, "--angle", repr(angle)]
    argv += ["--control-dt", repr(control_dt), "--duration", repr(duration)]
    one_run(tmp_path, capsys, table, argv)


@settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    table=spacecraft,
    n_segments=st.one_of(st.integers(1, 4), st.integers(-1, 4)),
    control_dt=st.floats(-3.5, -1.0).map(lambda e: 10.0**e),
)
def test_every_short_mujoco_slew_runs_or_is_refused_in_one_line(
    tmp_path, capsys, table, n_segments, control_dt
):
    argv = ["--plant", "mujoco", "--n-segments", str(n_segments), "--duration", "0.5"]
    one_run(tmp_path, capsys, table, argv + ["--control-dt", repr(control_dt)])


def test_the_drawn_inputs_both_ran_and_were_refused():
    """The two properties above saw both outcomes (else they would test one branch)."""
    if not OUTCOMES:
        pytest.skip("run with the two properties above")
    assert 0 in OUTCOMES and 2 in OUTCOMES
