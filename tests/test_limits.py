"""The limits study (spaceslew.studies.limits): the time-optimal times are ordered, each
modelled mode's residual is below its bound, the simulated robustness width agrees with
the analytic one and the robust profile's is wider, and the table and CLI hold together."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.cli import main
from spaceslew.control.base import Measurement, Target
from spaceslew.control.registry import build_controller
from spaceslew.control.time_optimal import rigid_profile
from spaceslew.control.time_optimal_robustness import robustness_width
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.studies.compare import Entry
from spaceslew.studies.limits import (
    REFERENCE,
    THRESHOLD,
    design_time,
    detuned,
    format_table,
    limit_entries,
    limits,
    sweep_errors,
    width,
)

BASE = rest_to_rest(15.0)
SLEW = math.radians(15.0)  # rad


def test_time_optimal_times_are_ordered_from_the_rigid_limit():
    """rigid (eq 10) <= TO(1) <= TO(2) <= TO(3) <= robust: each adds constraints."""
    rows = {e.label: e for e in limit_entries()}
    labels = [REFERENCE, "time-optimal-1", "time-optimal-2", "time-optimal-3"]
    times = [design_time(rows[label], BASE) for label in [*labels, "robust-time-optimal"]]
    p = DEFAULT_SPACECRAFT
    assert times[0] == pytest.approx(2.0 * math.sqrt(p.total_inertia * SLEW / p.max_torque))
    assert all(a <= b for a, b in zip(times, times[1:], strict=False)), times
    assert times[1] / times[0] == pytest.approx(1.0226, abs=1e-4)  # measured, issue 13
    assert design_time(rows["smooth-tuned"], BASE) is None  # no planned manoeuvre


@pytest.mark.parametrize("n_modes", [1, 2, 3])
def test_each_modelled_mode_is_left_below_its_bound(n_modes):
    law = build_controller("time-optimal", DEFAULT_SPACECRAFT, {"n_modes": n_modes})
    law.plan(0.0, Measurement(-SLEW, 0.0), Target.fixed(0.0))
    model = build_modal_model(DEFAULT_SPACECRAFT)
    omega, gain = model.omega[1 : n_modes + 1], model.modal_input[1 : n_modes + 1]
    rigid = rigid_profile(DEFAULT_SPACECRAFT.total_inertia, DEFAULT_SPACECRAFT.max_torque, SLEW)
    ratios = law.profile.residual_energy(omega, gain) / rigid.residual_energy(omega, gain)
    assert np.all(ratios <= 1e-12)


def test_detuning_scales_every_flexible_frequency_and_keeps_the_shapes():
    nominal = build_modal_model(DEFAULT_SPACECRAFT)
    shifted = build_modal_model(detuned(DEFAULT_SPACECRAFT, -0.2))
    np.testing.assert_allclose(shifted.omega[1:], 0.8 * nominal.omega[1:], rtol=1e-8)
    np.testing.assert_allclose(np.abs(shifted.modal_input), np.abs(nominal.modal_input), rtol=1e-9)


def test_width_interpolates_in_amplitude_and_clips_at_the_ends():
    errors = [-10.0, -5.0, 0.0, 5.0, 10.0]
    ratios = [(x / 5.0) ** 2 * THRESHOLD for x in errors]  # amplitude linear in x
    assert width(errors, ratios, THRESHOLD) == pytest.approx([-5.0, 5.0])
    assert width(errors, [0.0] * 5, THRESHOLD) == [-10.0, 10.0]
    assert width(errors, [1.0] * 5, THRESHOLD) == [0.0, 0.0]


@pytest.fixture(scope="module")
def small_study():
    """Rigid, TO(1) and robust TO(1) on the modal plant, +-10 % in 2.5 % steps, 4 s runs."""
    entries = [
        Entry(REFERENCE, "time-optimal", {"n_modes": 0}),
        Entry("time-optimal-1", "time-optimal", {"n_modes": 1}),
        Entry("robust-1", "robust-time-optimal", {"n_modes": 1}),
    ]
    base = BASE.with_(control_dt=2e-3, duration=4.0)
    study = limits(base, entries, sweep_errors(10.0, 2.5), ("modal",), workers=2, progress=False)
    return study.as_dict()


def test_simulated_width_is_the_analytic_one_and_robust_is_wider(small_study):
    rows = {row["law"]: row for row in small_study["rows"]}
    assert rows[REFERENCE]["width_pct"] == [0.0, 0.0]
    assert rows[REFERENCE]["modal"]["residual_energy_ratio"] == 1.0
    model = build_modal_model(DEFAULT_SPACECRAFT)
    w, b = model.omega[1:], model.modal_input[1:]
    law = build_controller("time-optimal", DEFAULT_SPACECRAFT, {"n_modes": 1})
    law.plan(0.0, Measurement(-SLEW, 0.0), Target.fixed(0.0))
    rigid = rigid_profile(DEFAULT_SPACECRAFT.total_inertia, DEFAULT_SPACECRAFT.max_torque, SLEW)
    # The same sweep in closed form (every retained mode, the open-loop profile after T):
    # the simulated residual energies are the analytic ones to the sampling's O((w h)^2).
    errors = np.array(small_study["frequency_errors_pct"]) / 100.0
    exact = [law.profile.residual_energy(w * (1 + x), b).sum() for x in errors]
    exact = np.array(exact) / rigid.residual_energy(w, b).sum()
    np.testing.assert_allclose(small_study["sensitivity"]["time-optimal-1"], exact, rtol=2e-3)
    # Mode 1 alone (time_optimal_robustness.robustness_width) gives nearly the same band.
    analytic = robustness_width(law.profile, model.omega[1], model.modal_input[1])
    assert rows["time-optimal-1"]["width_pct"] == pytest.approx(analytic, abs=1.0)
    lower, upper = rows["time-optimal-1"]["width_pct"]
    robust_lower, robust_upper = rows["robust-1"]["width_pct"]
    assert robust_lower < lower < 0.0 < upper < robust_upper


def test_table_has_units_and_one_line_per_law(small_study):
    text = format_table(small_study)
    lines = text.splitlines()
    assert "T (s)" in lines[0] and "E modal (J)" in lines[0] and "width (%)" in lines[0]
    assert [line.split()[0] for line in lines[2:5]] == [REFERENCE, "time-optimal-1", "robust-1"]


def test_bad_sweep_and_entries_are_refused(capsys):
    with pytest.raises(ParameterError, match="multiple"):
        sweep_errors(10.0, 3.0)
    with pytest.raises(ParameterError, match="first entry"):
        limits(BASE, [Entry("zv", "zv")], [0.0], progress=False)
    assert main(["limits", "--step", "40", "--max-error", "30"]) == 2
    assert "step" in capsys.readouterr().err


def test_figures_are_catalogued_and_drawn_with_units(small_study):
    from spaceslew.studies.figures import CATALOGUE
    from spaceslew.viz.figures import figure_names
    from spaceslew.viz.limits_plots import plot_pareto, plot_sensitivity

    assert CATALOGUE.names() == [*figure_names(), "sensitivity", "pareto"]
    import matplotlib.pyplot as plt

    for fig in (plot_sensitivity(small_study), plot_pareto(small_study)):
        labels = [label for ax in fig.axes for label in (ax.get_xlabel(), ax.get_ylabel())]
        plt.close(fig)
        assert all(label and label.endswith(")") for label in labels), labels


def test_sweep_as_batches_gives_the_single_runs_numbers():
    """Each law's detuned sweep is one batch; every run's metrics are its single run's
    (the batch and single modal plants agree to round-off)."""
    from spaceslew.studies.limits import sweep_metrics
    from spaceslew.studies.parallel import simulate_metrics

    base = BASE.with_(control_dt=2e-3, duration=2.5, plant="modal")
    laws = [("time-optimal", {"n_modes": 0}), ("smooth", {})]  # a looped and an array law
    scenarios = [
        base.with_(spacecraft=detuned(DEFAULT_SPACECRAFT, x), law=law, settings=settings)
        for law, settings in laws
        for x in (0.0, 0.15)
    ]
    batched = sweep_metrics(scenarios, 1, "limits", False)
    for scenario, metrics in zip(scenarios, batched, strict=True):
        single = simulate_metrics(scenario)
        assert metrics.keys() == single.keys()
        for key, value in single.items():
            assert metrics[key] == (value if value is None else pytest.approx(value, rel=1e-9))
