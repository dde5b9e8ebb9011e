"""Plots: headless figures with labelled axes and units, the curves they draw are the
physics they claim (switching curves, limits, smoothing functions)."""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from spaceslew.control.base import Measurement, Target  # noqa: E402
from spaceslew.control.intercept import RigidIntercept  # noqa: E402
from spaceslew.control.smooth import SmoothSlew  # noqa: E402
from spaceslew.params import DEFAULT_SPACECRAFT  # noqa: E402
from spaceslew.sim.results import SlewResult  # noqa: E402
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest  # noqa: E402
from spaceslew.sim.simulate import run  # noqa: E402
from spaceslew.viz import plots  # noqa: E402

I_TOTAL = DEFAULT_SPACECRAFT.total_inertia
U0 = DEFAULT_SPACECRAFT.max_torque


def _modal(law: str, settings: dict) -> SlewResult:
    scenario = rest_to_rest(
        15.0, plant="modal", law=law, settings=settings, duration=1.5, control_dt=2e-3
    )
    return run(scenario)


@pytest.fixture(scope="module")
def smooth_result() -> SlewResult:
    return _modal("smooth", dict(FIG3_SETTINGS))


@pytest.fixture(scope="module")
def bang_result() -> SlewResult:
    return _modal("bang-bang", {})


@pytest.fixture(autouse=True)
def no_pyplot_figures():
    """The plots never register figures with pyplot (object API only)."""
    yield
    assert plt.get_fignums() == []


def _assert_labelled(fig) -> None:
    for ax in fig.axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert label and "(" in label and label.endswith(")"), label


def _render(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=40)
    return buffer.getvalue()


def test_every_plot_renders_headless_with_units(smooth_result, bang_result):
    reference = RigidIntercept(-math.radians(15.0), 0.0, I_TOTAL, U0).trace(1.5)
    both = [smooth_result, bang_result]
    figures = [
        plots.plot_control(both, ["smooth", "bang-bang"], reference=reference),
        plots.plot_elastic_energy(both),
        plots.plot_phase_plane(both, switching=plots.result_switching_function(smooth_result)),
        plots.plot_overview(smooth_result, reference=reference, title="overview"),
        plots.plot_smoothing_functions([0.5, 0.93], [0.35, 1.0]),
        plots.plot_intercept(
            RigidIntercept(-1.0, 0.035, I_TOTAL, U0, math.radians(5.0)),
            RigidIntercept(-1.0, 0.035, I_TOTAL, U0),
        ),
    ]
    assert matplotlib.get_backend().lower() == "agg"
    for fig in figures:
        _assert_labelled(fig)
        assert _render(fig).startswith(b"\x89PNG")


def test_control_plot_draws_the_limits_and_a_dashed_reference(smooth_result):
    reference = RigidIntercept(-math.radians(15.0), 0.0, I_TOTAL, U0).trace(1.5)
    ax = plots.plot_control(smooth_result, ["smooth"], reference=reference).axes[0]
    flat = [line for line in ax.lines if np.ptp(line.get_ydata()) == 0]
    assert sorted(float(line.get_ydata()[0]) for line in flat) == [-U0, U0]
    dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
    assert len(dashed) == 1 and np.array_equal(dashed[0].get_ydata(), reference.torque)
    assert np.max(np.abs(reference.torque)) == U0


def test_energy_axis_is_logarithmic_and_skips_the_rigid_start(bang_result):
    ax = plots.plot_elastic_energy(bang_result).axes[0]
    assert ax.get_yscale() == "log"
    drawn = ax.lines[0].get_ydata()
    assert bang_result.elastic_energy[0] == 0.0 and np.isnan(drawn[0])
    positive = bang_result.elastic_energy > plots.ENERGY_FLOOR_J
    assert np.array_equal(drawn[positive], bang_result.elastic_energy[positive])


def test_bang_bang_switching_curve_is_the_parabola_of_eq_8(bang_result):
    """s = e + I e_dot |e_dot| / (2 u0) = 0 on e = -I e_dot |e_dot| / (2 u0)."""
    switching = plots.result_switching_function(bang_result)
    lines = plots.switching_curve(switching, (-20.0, 20.0), (-12.0, 12.0))
    e, rate = np.radians(np.concatenate(lines)).T
    assert np.allclose(e, -I_TOTAL * rate * np.abs(rate) / (2.0 * U0), rtol=0, atol=1e-12)
    assert np.min(np.degrees(rate)) < -10 and np.max(np.degrees(rate)) > 10


def test_smooth_switching_curve_is_bounded_by_e_switch_and_through_the_origin(smooth_result):
    """Eq (21): s = 0 is e = -(|e_switch|/2)[tanh(..) + tanh(..)], inside |e| <= |e_switch|,
    at -|e_switch| sgn(e_dot) for large |e_dot|, 0 at e_dot = 0."""
    controller = SmoothSlew(I_TOTAL, U0, **FIG3_SETTINGS)
    controller.plan(0.0, Measurement(-math.radians(15.0), 0.0), Target())
    e_switch = math.degrees(abs(controller.line_angle))
    switching = plots.result_switching_function(smooth_result)
    (line,) = plots.switching_curve(switching, (-20.0, 20.0), (-12.0, 12.0), n=2001)
    e, rate = line.T
    beta = FIG3_SETTINGS["beta"]  # phi = 0: the two tanh terms are equal
    assert np.allclose(e, -e_switch * np.tanh(np.radians(rate) / (1.0 - beta)), atol=1e-12)
    assert np.max(np.abs(e)) <= e_switch
    assert e[0] == pytest.approx(e_switch, rel=1e-5) and e[-1] == pytest.approx(
        -e_switch, rel=1e-5
    )
    assert np.interp(0.0, rate, e) == pytest.approx(0.0, abs=1e-9)
    assert 7.0 < e_switch < 8.0  # about half the 15 deg slew (eq 22 with the rise, eq 33)


def test_switching_curve_is_cut_to_the_window(bang_result):
    switching = plots.result_switching_function(bang_result)
    for line in plots.switching_curve(switching, (-5.0, 5.0), (-12.0, 12.0)):
        assert np.all(np.abs(line[:, 0]) <= 5.0)


def test_laws_without_a_switching_curve_draw_none(bang_result):
    other = SlewResult(
        bang_result.series,
        bang_result.coordinate_name,
        bang_result.coordinates,
        {**bang_result.metadata, "law": "lqr"},
    )
    assert plots.result_switching_function(other) is None


def test_fig2_curves_are_eqs_11_and_12():
    fig = plots.plot_smoothing_functions([0.0, 0.5, 0.93], 0.35)
    ax_tanh, ax_m = fig.axes
    curves = [line for line in ax_tanh.lines if line.get_linestyle() != "--"]
    s = curves[0].get_xdata()
    away = np.abs(s) > 0.3
    gaps = [np.max(np.abs(c.get_ydata()[away] - np.sign(s[away]))) for c in curves]
    assert gaps == sorted(gaps, reverse=True) and gaps[-1] < 0.01  # alpha -> 1: sgn
    for alpha, curve in zip([0.0, 0.5, 0.93], curves, strict=True):
        assert np.allclose(curve.get_ydata(), np.tanh(s / (1.0 - alpha)))
    t, m = ax_m.lines[0].get_xdata(), ax_m.lines[0].get_ydata()
    assert np.all(m[t <= 0] == 0.0) and np.all(m[t >= 0.35] == 1.0)
    assert np.all(np.diff(m) >= 0)


def test_mismatched_labels_are_refused(smooth_result):
    from spaceslew.errors import ParameterError

    with pytest.raises(ParameterError, match="labels"):
        plots.plot_control([smooth_result], ["a", "b"])


def test_smooth_phase_plane_names_eq_21_and_notes_its_vertical_branch(smooth_result):
    """The vertical part of the smooth law's switching line is eq (21)'s tanh terms
    saturating, not a parabola: the figure says so beside it."""
    label, note = plots.switching_label_of(smooth_result)
    fig = plots.plot_overview(
        smooth_result,
        switching=plots.result_switching_function(smooth_result),
        switching_label=(label, note),
    )
    phase = fig.axes[2]
    assert "eq (21)" in phase.get_legend_handles_labels()[1][-1]
    assert [t.get_text() for t in phase.texts] == [note] and "vertical" in note


def test_energy_level_is_drawn_dotted_with_its_label(smooth_result):
    fig = plots.plot_overview(smooth_result, energy_level=(1e-3, "static bending: 1e-3 J"))
    handles, labels = fig.axes[1].get_legend_handles_labels()
    assert "static bending: 1e-3 J" in labels
    level = handles[labels.index("static bending: 1e-3 J")]
    assert level.get_linestyle() == ":" and set(level.get_ydata()) == {1e-3}
