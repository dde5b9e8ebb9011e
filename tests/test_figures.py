"""Figures: the exact rigid-body references, the catalogue, `spaceslew figures` and its
report."""

from __future__ import annotations

import argparse
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from spaceslew.cli import figures as cli_figures  # noqa: E402
from spaceslew.control.intercept import RigidIntercept  # noqa: E402
from spaceslew.control.rigid import rest_to_rest_time  # noqa: E402
from spaceslew.control.tracking import parabolic_switching_function  # noqa: E402
from spaceslew.errors import ParameterError  # noqa: E402
from spaceslew.params import DEFAULT_SPACECRAFT  # noqa: E402
from spaceslew.sim.results import load_result  # noqa: E402
from spaceslew.sim.scenario import rest_to_rest  # noqa: E402
from spaceslew.viz import figures, plots  # noqa: E402
from spaceslew.viz.figures import (  # noqa: E402
    CATALOGUE,
    FigureCatalogue,
    FigureOptions,
    FigureSpec,
    figure_spec,
    make_figures,
)

I_TOTAL = DEFAULT_SPACECRAFT.total_inertia
U0 = DEFAULT_SPACECRAFT.max_torque
PAPER_FIGURES = ["fig2", "fig3", "fig4", "fig5", "fig6", "fig8", "fig8_flexible_only"]
FIG6 = {"e0": -math.radians(57.3), "e_dot0": math.radians(2.0), "accel": math.radians(5.0)}


@pytest.fixture(autouse=True)
def no_pyplot_figures():
    yield
    assert plt.get_fignums() == []


# --- exact rigid-body references -------------------------------------------------------


def test_rest_to_rest_reference_is_eq_10_with_the_switch_at_half_time():
    angle = math.radians(15.0)
    ref = RigidIntercept(-angle, 0.0, I_TOTAL, U0)
    t1, t_f = ref.times
    assert t_f == pytest.approx(rest_to_rest_time(angle, I_TOTAL, U0), rel=1e-12)
    assert t1 == pytest.approx(t_f / 2, rel=1e-12)
    state = ref.sample(np.array([0.0, t1, t_f, 2 * t_f]))
    assert state["error"][0] == -angle
    assert state["error"][1] == pytest.approx(-angle / 2, rel=1e-12)  # symmetric, eq (29)
    assert np.allclose(state["error"][2:], 0.0, atol=1e-15)
    assert np.allclose(state["error_rate"][2:], 0.0, atol=1e-15)
    t = np.linspace(0.0, t_f, 1001)
    torque = ref.sample(t)["torque"]
    assert np.all(torque[t < t1] == U0) and np.all(torque[(t > t1) & (t < t_f)] == -U0)


def test_accelerating_target_reference_is_the_rigid_body_under_its_torque():
    """Integrating I e_ddot = u(t) - I a with the reference's own torque history (an
    independent integrator, to 1e-12) lands on the origin at t_f; the switch lies on
    s_p = 0 (eq 36) and not at e_hat0 / 2: the parabolas are asymmetric (eq 43)."""
    ref = RigidIntercept(FIG6["e0"], FIG6["e_dot0"], I_TOTAL, U0, FIG6["accel"])
    t1, t_f = ref.times
    a = I_TOTAL * FIG6["accel"]

    def arc(span, start):
        u = float(ref.sample(np.array([0.5 * sum(span)]))["torque"][0])  # held on the arc
        return solve_ivp(
            lambda t, y: [y[1], (u - a) / I_TOTAL], span, start, rtol=1e-12, atol=1e-14
        )

    first = arc((0.0, t1), [FIG6["e0"], FIG6["e_dot0"]])
    second = arc((t1, t_f), first.y[:, -1])
    e_switch, rate_switch = ref.switch
    assert first.y[:, -1] == pytest.approx([e_switch, rate_switch], abs=1e-9)
    assert second.y[:, -1] == pytest.approx([0.0, 0.0], abs=1e-9)
    assert parabolic_switching_function(e_switch, rate_switch, a, I_TOTAL, U0) == pytest.approx(
        0.0, abs=1e-12
    )
    ratio = e_switch / ref.rest_angle
    assert ratio == pytest.approx((U0 - a) / (2 * U0), rel=1e-12)  # eq (43), sgn(s_p0) = -1
    assert abs(ratio - 0.5) > 0.2
    hold = ref.sample(np.array([1.1 * t_f]))["torque"][0]
    assert hold == pytest.approx(a)  # the torque that keeps up with the target


# --- registry and make_figures ------------------------------------------------------------


@pytest.fixture(scope="module")
def quick_figures(tmp_path_factory):
    from spaceslew.studies.figures import run_in_parallel

    out = tmp_path_factory.mktemp("figures")
    options = FigureOptions(plant="modal", quick=True)
    report = make_figures(out, options, progress=False, run_many=run_in_parallel)
    return out, report


def test_runs_made_in_parallel_are_the_runs_of_the_figure(quick_figures):
    from spaceslew.sim.simulate import run

    out, _ = quick_figures
    scenario = figures.planned_runs(figure_spec("fig3"), FigureOptions(plant="modal", quick=True))
    alone = run(next(iter(scenario.values())), progress=False)
    saved = load_result(out / "fig3")
    assert saved.series.keys() == alone.series.keys()
    for key, values in alone.series.items():
        np.testing.assert_array_equal(saved.series[key], values, err_msg=key)


def test_quick_figures_write_every_png_with_its_runs_and_report(quick_figures):
    out, report = quick_figures
    assert [p.name for p in report.pngs] == [f"{name}.png" for name in PAPER_FIGURES]
    for png in report.pngs:
        assert png.read_bytes().startswith(b"\x89PNG")
    for name in ("fig3", "fig4", "fig6"):
        result = load_result(out / name)
        assert result.metadata["plant"] == "modal"
        assert (out / name / "summary.json").is_file()
        assert (out / name / "replay.rrd").stat().st_size > 0
    # two-body results are replayed with their own scene (write_replay dispatches)
    assert load_result(out / "fig8").metadata["system"] == "r2p2"
    assert (out / "fig8" / "replay.rrd").stat().st_size > 0
    lines = report.report.read_text().splitlines()
    table = [
        line for line in lines if line.startswith("| fig") and not line.startswith("| figure")
    ]
    # Fig 4 carries the LQR overlay run (spaceslew.studies.compare) beside the smooth law.
    expected = ["| fig3", "| fig4", "| fig4", "| fig6", "| fig8", "| fig8_flexible_only"]
    assert [line.split(" | ")[0] for line in table] == expected


def test_figures_have_labelled_axes_with_units(quick_figures):
    out, _ = quick_figures
    options = FigureOptions(plant="modal", quick=True)
    for name in PAPER_FIGURES:
        spec = figure_spec(name)
        runs = figures.planned_runs(spec, options)
        results = {label: load_result(out / name) for label in runs}
        fig = spec.draw(results, options)
        assert len(fig.axes) >= 2, name
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label and "(" in label and label.endswith(")"), (name, label)


def test_quick_runs_reach_the_target(quick_figures):
    """Even shortened, every run gets its hub onto the target to within 2 deg."""
    out, _ = quick_figures
    for name in ("fig3", "fig4", "fig6"):
        assert abs(load_result(out / name).metrics()["final_error_deg"]) < 2.0, name


def test_catalogued_figure_and_overlay_are_run_saved_and_drawn(tmp_path):
    main = rest_to_rest(10.0, plant="modal", duration=0.2, control_dt=5e-3)
    seen = {}

    def draw(results, options):
        seen["labels"] = list(results)
        return plots.plot_control(list(results.values()), list(results))

    catalogue = FigureCatalogue.of(
        [FigureSpec("figx", "a test figure", lambda o: {"main": main}, draw)],
        {"figx": [("Extra Run!", lambda o: main.with_(law="bang-bang", settings={}))]},
    )
    options = FigureOptions(plant="modal", replays=False)
    report = make_figures(tmp_path, options, ["figx"], progress=False, catalogue=catalogue)
    assert seen["labels"] == ["main", "Extra Run!"]
    assert load_result(tmp_path / "figx").metadata["law"] == "smooth"
    assert load_result(tmp_path / "figx" / "extra-run").metadata["law"] == "bang-bang"
    assert [r.label for r in report.runs] == ["main", "Extra Run!"]
    assert (tmp_path / "figx.png").is_file() and (tmp_path / "report.md").is_file()
    assert not (tmp_path / "figx" / "replay.rrd").exists()


def test_overlay_label_clash_and_unknown_figure_are_refused():
    clash = {"fig3": [("smooth (Fig 3 settings)", lambda o: rest_to_rest(1.0))]}
    catalogue = FigureCatalogue(CATALOGUE.figures, clash)
    with pytest.raises(ParameterError, match="already has a run"):
        catalogue.planned_runs(figure_spec("fig3"), FigureOptions())
    with pytest.raises(ParameterError, match="available"):
        figure_spec("fig99")


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="spaceslew")
    cli_figures.register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_makes_the_analytic_figures(tmp_path, capsys):
    argv = ["figures", "--out", str(tmp_path), "--plant", "modal", "--only", "fig2", "fig5"]
    assert _cli([*argv, "--quiet"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(tmp_path / n) for n in ("fig2.png", "fig5.png", "report.md")]
    with pytest.raises(ParameterError, match="unknown figure"):
        _cli(["figures", "--out", str(tmp_path), "--only", "fig1"])


def test_figures_default_to_the_paper_and_add_the_studies_on_request():
    from spaceslew.studies import figures as study_figures

    assert study_figures.default_names() == PAPER_FIGURES
    with_studies = study_figures.default_names(with_studies=True)
    assert with_studies == [*PAPER_FIGURES, "sensitivity", "pareto"]
    assert all(name in study_figures.CATALOGUE.figures for name in with_studies)
