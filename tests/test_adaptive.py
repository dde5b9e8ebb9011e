"""The re-plan from a modal state and the adaptive-time-optimal law (modal plant)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.adaptive import AdaptiveTimeOptimal
from spaceslew.control.base import Measurement, Target
from spaceslew.control.registry import LAWS, build_controller
from spaceslew.control.replan import WarmStart, plan_state, replan
from spaceslew.control.time_optimal import time_optimal_profile
from spaceslew.errors import ParameterError
from spaceslew.params import SpacecraftParams
from spaceslew.reference.modal import build_modal_model
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_modal import BatchModalPlant

DESIGN = SpacecraftParams()
MODEL = build_modal_model(DESIGN)
OMEGA, GAIN = np.array(MODEL.omega[:4]), np.array(MODEL.modal_input[:4])
OMEGA_ALL, GAIN_ALL = np.array(MODEL.omega), np.array(MODEL.modal_input)
U = 0.95 * DESIGN.max_torque
SLEW = math.radians(15.0)
DT = 1e-3


@pytest.fixture(autouse=True)
def _one_blas_thread():
    with threadpool_limits(1):
        yield


def _rest(angle: float) -> np.ndarray:
    state = np.zeros((4, 2))
    state[0, 0] = -angle
    return state


def test_replan_from_rest_is_the_time_optimal_profile():
    profile = time_optimal_profile(DESIGN.total_inertia, U, SLEW, OMEGA[1:])
    guess = np.array(profile.switch_times[1:]) * (1.0 + 1e-3)  # a perturbed structure
    plan = replan(OMEGA, GAIN, _rest(SLEW), U, warm_start=WarmStart(guess, 1.0))
    times = plan.switch_times[0][plan.amplitudes[0] != 0.0]
    assert not plan.fallback[0] and plan.margin[0] > 0.0
    np.testing.assert_allclose(times, profile.switch_times, atol=1e-12)


def _mid_bang_states(n: int) -> tuple[np.ndarray, ...]:
    """Dispersed models and their exact state 0.9 s into the design's first bang."""
    profile = time_optimal_profile(DESIGN.total_inertia, 0.97 * DESIGN.max_torque, SLEW, OMEGA[1:])
    times, amplitudes = np.array(profile.switch_times), np.array(profile.amplitudes)
    crafts = [
        replace(DESIGN, flexural_rigidity=DESIGN.flexural_rigidity * (0.9 + 0.2 * i / n))
        for i in range(n)
    ]
    models = [build_modal_model(c) for c in crafts]
    omega = np.array([m.omega[:4] for m in models])
    gain = np.array([m.modal_input[:4] for m in models])
    state = plan_state(omega, gain, times, amplitudes, 0.97 * DESIGN.max_torque, 0.9, _rest(SLEW))
    start = plan_state(OMEGA, GAIN, times, amplitudes, 0.97 * DESIGN.max_torque, 0.9, _rest(SLEW))
    later = times[times > 0.9] - 0.9
    warm = WarmStart(later, 1.0, OMEGA, GAIN, start, 0.97 * DESIGN.max_torque)
    return omega, gain, state, warm


def test_the_plan_brings_the_model_exactly_to_rest_and_batch_equals_scalar():
    omega, gain, state, warm = _mid_bang_states(2)
    batch = replan(omega, gain, state, U, warm_start=warm)
    end = plan_state(
        omega, gain, batch.switch_times, batch.amplitudes, batch.max_torque, batch.duration, state
    )
    assert np.max(np.abs(end[:, 0, :])) < 1e-10  # rad, rad/s
    assert np.max(np.abs(gain[:, 1:] * end[:, 1:, 0])) < 1e-10  # each mode's hub angle
    assert np.all(batch.margin > 0.0)
    for i in range(2):
        one = replan(omega[i], gain[i], state[i], U, warm_start=warm)
        np.testing.assert_allclose(one.duration[0], batch.duration[i], rtol=1e-12)


def _fly(law, crafts, e0: float, duration: float):
    n = len(crafts)
    plant = BatchModalPlant(crafts, np.full(n, e0), np.zeros(n), DT)
    inertia = np.array([c.total_inertia for c in crafts])
    return run_batch(plant, law, Target(), duration, DESIGN.max_torque, inertia, keep=n)


def test_nominal_settles_within_the_target_with_a_thousandth_of_bang_bangs_residual():
    entry = LAWS["adaptive-time-optimal"]
    law = build_controller("adaptive-time-optimal", DESIGN, {}, DT)
    assert entry.rest_to_rest and not law.needs_modal_state
    outcome = _fly(law, [DESIGN], -SLEW, 4.0)
    ratio = outcome.metrics["settle_time"][0] / outcome.metrics["t_rigid"][0]
    assert ratio <= 1.06
    assert law.identification_fallbacks == 0 and law.replan_refusals == 0
    bang = _fly(build_controller("bang-bang", DESIGN, {}, DT), [DESIGN], -SLEW, 6.0)
    residual = outcome.metrics["residual_elastic_energy"][0]
    assert residual <= 1e-3 * bang.metrics["residual_elastic_energy"][0]


def test_the_residual_is_the_modes_the_plan_leaves_out():
    """A plan on 3 modes leaves modes 4 and up ringing (each torque step rings mode k with
    energy (du b_k / omega_k)^2 / 2); at its end the modes it cancels hold a small share."""
    law = AdaptiveTimeOptimal(DESIGN, DT, n_modes=3)
    plant = BatchModalPlant([DESIGN], np.full(1, -SLEW), np.zeros(1), DT)
    law.plan(0.0, Measurement(*plant.reset()), Target())
    measured = plant.measure()
    while plant.time() < 2.9:  # s, past the plan's end (about 2.65 s)
        measured = plant.step(np.atleast_1d(law(plant.time(), Measurement(*measured))))
    energy = 0.5 * (plant.eta_dot[0, 1:] ** 2 + plant._omega2[0, 1:] * plant.eta[0, 1:] ** 2)
    assert np.sum(energy[:3]) < 0.05 * np.sum(energy[3:])
    steps = np.diff(np.concatenate([[0.0], np.array(law._torques)[:, 0], [0.0]]))
    random_phase = 0.5 * (GAIN_ALL[4:] / OMEGA_ALL[4:]) ** 2 * np.sum(steps**2)
    assert 0.1 < np.sum(energy[3:]) / np.sum(random_phase) < 10.0


def test_a_run_no_solver_plans_on_every_mode_is_planned_on_three(monkeypatch):
    import spaceslew.control.adaptive as adaptive

    solve = adaptive.replan

    def three_only(omega, *args, **kwargs):
        if np.shape(omega)[-1] > 4:
            raise ParameterError("no plan on more than 3 modes")
        return solve(omega, *args, **kwargs)

    monkeypatch.setattr(adaptive, "replan", three_only)
    law = AdaptiveTimeOptimal(DESIGN, DT)
    outcome = _fly(law, [DESIGN], -SLEW, 4.0)
    assert law.replan_refusals == 0
    assert outcome.metrics["settle_time"][0] / outcome.metrics["t_rigid"][0] <= 1.06
    assert np.count_nonzero(law._plan_now.amplitudes[0]) < 25  # a 3-mode plan's switches


def test_plan_delay_is_honoured_and_batch_equals_scalar():
    crafts = [replace(DESIGN, hub_inertia=DESIGN.hub_inertia * f) for f in (0.92, 1.08)]
    runs = {}
    for delay in (1, 7):
        law = AdaptiveTimeOptimal(DESIGN, DT, plan_delay_steps=delay)
        outcome = _fly(law, crafts, -SLEW, 1.0)
        data_step = int(0.9 * 2.0 * math.pi / OMEGA[1] / DT)
        assert law._plan_start == pytest.approx((data_step + delay) * DT)
        runs[delay] = outcome.series["torque"]
    # until the plan takes effect the torque is the design's first bang
    assert np.array_equal(runs[1][:900], runs[7][:900])
    alone = AdaptiveTimeOptimal(DESIGN, DT, plan_delay_steps=1)
    single = _fly(alone, crafts[1:], -SLEW, 1.0).series["torque"][:, 0]
    np.testing.assert_allclose(single, runs[1][:, 1], rtol=0, atol=1e-9)
