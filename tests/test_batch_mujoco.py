"""The MuJoCo batch plant (mujoco.batch) against the single-run MuJoCo plant, and one
run's divergence reported for that run while the others go on."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.base import Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.batch_loop import run_batch
from spaceslew.sim.batch_mujoco import BatchMujocoPlant
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

N_SEGMENTS = 5
DURATION_S = 0.4


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """The shapers' modal models: one BLAS thread (see tests/test_batch_laws.py)."""
    with threadpool_limits(1):
        yield


def _crafts(n: int) -> list:
    rng = np.random.default_rng(5)
    return [
        replace(
            DEFAULT_SPACECRAFT,
            flexural_rigidity=20.0 * (1 + 0.2 * rng.uniform(-1, 1)),
            linear_density=1.0 + 0.1 * rng.uniform(-1, 1),
            tip_mass=0.2 * rng.uniform(0, 1),
            max_torque=5.0 * (1 + 0.1 * rng.uniform(-1, 1)),
        )
        for _ in range(n)
    ]


@pytest.mark.parametrize("law", ["smooth", "zvd", "smooth-zv"])
def test_batch_mujoco_agrees_with_single_runs(law: str) -> None:
    """8 dispersed runs (EI, density, tip mass, torque limit): hub angle <= 1e-9 rad and
    elastic energy <= 1e-9 of its peak against each run alone through dm_control."""
    crafts, n = _crafts(8), 8
    e0 = -np.radians(np.linspace(8.0, 20.0, n))
    settings = dict(FIG3_SETTINGS) if law.startswith("smooth") else {}
    plant = BatchMujocoPlant(crafts, e0, np.zeros(n), 1e-3, N_SEGMENTS, threads=2)
    controller = build_batch_controller(law, [DEFAULT_SPACECRAFT] * n, [settings] * n, 1e-3)
    inertia = np.array([c.total_inertia for c in crafts])
    outcome = run_batch(plant, controller, Target(), DURATION_S, 5.0, inertia, keep=n)
    for i in range(n):
        alone = run(
            rest_to_rest(
                math.degrees(-e0[i]), plant="mujoco", law=law, settings=settings,
                spacecraft=crafts[i], design=DEFAULT_SPACECRAFT, duration=DURATION_S,
                n_segments=N_SEGMENTS,
            )
        )  # fmt: skip
        assert np.max(np.abs(alone.hub_angle - outcome.series["hub_angle"][:, i])) <= 1e-9
        energy = outcome.series["elastic_energy"][:, i]
        assert np.max(np.abs(alone.elastic_energy - energy)) <= 1e-9 * np.max(energy)
        tip = outcome.series["tip_deflection"][:, i]
        assert np.max(np.abs(alone.tip_deflection - tip)) <= 1e-9
        assert outcome.status[i] == "ok"


def test_one_diverging_run_is_reported_and_the_others_go_on() -> None:
    plant = BatchMujocoPlant([DEFAULT_SPACECRAFT] * 3, np.full(3, -0.2), np.zeros(3), 1e-3, 3)
    plant.reset()
    plant.step(np.ones(3))
    plant._fields["qvel"][1, 0] = 1e12  # beyond MuJoCo's mjMAXVAL: it resets that run
    plant.step(np.ones(3))
    failures = plant.failures()
    assert list(failures) == [1] and "invalid state" in failures[1]
    angle, rate = plant.step(np.ones(3))
    assert np.all(rate[[0, 2]] > 0.0) and rate[0] == rate[2]  # the others stepped on


def test_an_invalid_initial_state_fails_that_run_only() -> None:
    plant = BatchMujocoPlant(
        [DEFAULT_SPACECRAFT] * 3, np.full(3, -0.2), np.array([0.0, 1e12, 0.0]), 1e-3, 3
    )
    assert list(plant.failures()) == [1]
    controller = build_batch_controller("smooth", [DEFAULT_SPACECRAFT] * 3, [{}] * 3, 1e-3)
    outcome = run_batch(plant, controller, Target(), 0.05, 5.0, np.full(3, 11.0))
    assert outcome.status[0] == outcome.status[2] == "ok" and "initial state" in outcome.status[1]
    assert np.isnan(outcome.metrics["peak_torque"][1]) and outcome.metrics["peak_torque"][0] > 0
