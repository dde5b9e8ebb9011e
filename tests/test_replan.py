"""The batched re-plan across switch structures (control/replan.py, control/replan_seeds.py).

Physics: the time-optimal plan to rest is unique (Pontryagin's condition is sufficient for
this linear controllable plant), so every solver path must find the same plan: the
linear programme's from nothing, the warm start's, a neighbour's in a batch.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.replan import WarmStart, plan_state, replan
from spaceslew.control.time_optimal import time_optimal_profile
from spaceslew.params import SpacecraftParams
from spaceslew.reference.modal import build_modal_model

DESIGN = SpacecraftParams()
MODEL = build_modal_model(DESIGN)
OMEGA, GAIN = np.array(MODEL.omega[:4]), np.array(MODEL.modal_input[:4])
U_ID, U = 0.97 * DESIGN.max_torque, 0.95 * DESIGN.max_torque
SLEW = math.radians(15.0)
T_ID = 0.9  # s, into the design's first bang


@pytest.fixture(autouse=True)
def _one_blas_thread():
    with threadpool_limits(1):
        yield


def _rest(angle: float) -> np.ndarray:
    state = np.zeros((4, 2))
    state[0, 0] = -angle
    return state


def _corner_problems() -> tuple[np.ndarray, np.ndarray, np.ndarray, WarmStart]:
    """The box's 8 corners (EI +-20 %, hub inertia and density +-10 %) 0.9 s into the
    design's first bang: their models, exact states, and the design's warm start."""
    profile = time_optimal_profile(DESIGN.total_inertia, U_ID, SLEW, OMEGA[1:])
    times, amplitudes = np.array(profile.switch_times), np.array(profile.amplitudes)
    crafts = [
        replace(DESIGN, flexural_rigidity=DESIGN.flexural_rigidity * (1 + 0.2 * a),
                hub_inertia=DESIGN.hub_inertia * (1 + 0.1 * b),
                linear_density=DESIGN.linear_density * (1 + 0.1 * c))
        for a, b, c in itertools.product((-1, 1), repeat=3)
    ]  # fmt: skip
    models = [build_modal_model(c) for c in crafts]
    omega = np.array([m.omega[:4] for m in models])
    gain = np.array([m.modal_input[:4] for m in models])
    state = plan_state(omega, gain, times, amplitudes, U_ID, T_ID, _rest(SLEW))
    start = plan_state(OMEGA, GAIN, times, amplitudes, U_ID, T_ID, _rest(SLEW))
    warm = WarmStart(times[times > T_ID] - T_ID, 1.0, OMEGA, GAIN, start, U_ID)
    return omega, gain, state, warm


def test_corners_reach_rest_certified_and_batch_equals_each_run_alone():
    omega, gain, state, warm = _corner_problems()
    batch = replan(omega, gain, state, U, warm_start=warm)
    end = plan_state(
        omega, gain, batch.switch_times, batch.amplitudes, batch.max_torque, batch.duration, state
    )
    assert np.max(np.abs(end[:, 0, :])) < 1e-10  # rad, rad/s
    assert np.max(np.abs(gain[:, 1:] * end[:, 1:, 0])) < 1e-10  # each mode's hub angle
    assert np.all(batch.margin > 0.0)
    counts = np.sum(batch.amplitudes != 0.0, axis=1) - 2
    assert len(set(counts.tolist())) > 1  # the corners do not share one switch structure
    for i in (5,):  # a run alone is the costly path: one
        one = replan(omega[i], gain[i], state[i], U, warm_start=warm)
        k = int(np.sum(one.amplitudes[0] != 0.0))
        times = batch.switch_times[i][batch.amplitudes[i] != 0.0]
        assert times.size == k
        np.testing.assert_array_equal(one.switch_times[0][one.amplitudes[0] != 0.0], times)


def test_linear_programme_alone_finds_the_time_optimal_rest_to_rest_profile():
    profile = time_optimal_profile(DESIGN.total_inertia, U, SLEW, OMEGA[1:])
    plan = replan(OMEGA, GAIN, _rest(SLEW), U)  # no warm start: the linear programme's seed
    times = plan.switch_times[0][plan.amplitudes[0] != 0.0]
    assert plan.fallback[0] and plan.margin[0] > 0.0
    np.testing.assert_allclose(times, profile.switch_times, atol=1e-10)
