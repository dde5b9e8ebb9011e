"""Closed loop on both plants: t_rigid agreement, smoothing vs bang-bang, divergence."""

import math

import numpy as np
import pytest

from spaceslew.control.base import Target
from spaceslew.control.registry import build_controller
from spaceslew.errors import SimulationError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.plants import MujocoPlant
from spaceslew.sim.scenario import FIG4_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run, slew

SHORT_S = 0.5  # s, for interface checks


def test_both_plants_report_the_same_rigid_time():
    runs = [
        run(rest_to_rest(15.0, plant=p, n_segments=5, duration=SHORT_S))
        for p in ("mujoco", "modal")
    ]
    t_rigid = [r.metrics()["t_rigid"] for r in runs]
    assert t_rigid[0] == pytest.approx(t_rigid[1], rel=1e-9)
    assert t_rigid[0] == pytest.approx(
        2 * math.sqrt(DEFAULT_SPACECRAFT.total_inertia * math.radians(15) / 5.0)
    )


def test_smoothing_cuts_residual_energy_by_orders_of_magnitude_on_the_modal_plant():
    bang = run(rest_to_rest(15.0, plant="modal", law="bang-bang", settings={}, duration=10.0))
    smooth = run(rest_to_rest(15.0, plant="modal", settings=dict(FIG4_SETTINGS), duration=10.0))
    t_rigid = bang.metrics()["t_rigid"]
    after = bang.t > t_rigid + 1.0  # after both manoeuvres are over
    ratio = np.mean(bang.elastic_energy[after]) / np.mean(smooth.elastic_energy[after])
    assert ratio > 100.0


def test_sample_zero_is_the_initial_state_and_torque_is_held_per_period():
    result = run(rest_to_rest(15.0, plant="modal", duration=SHORT_S))
    assert result.t[0] == 0.0 and result.error[0] == pytest.approx(-math.radians(15))
    np.testing.assert_allclose(np.diff(result.t), 1e-3, rtol=1e-9)
    assert result.metadata["plant"] == "modal" and result.coordinate_name == "eta"


def test_a_diverging_mujoco_run_raises():
    target = Target()
    plant = MujocoPlant(DEFAULT_SPACECRAFT, target, -0.2, 0.0, 1e-3, n_segments=5)
    plant.physics.model.opt.timestep *= 200.0  # far beyond the explicit-spring stability limit
    controller = build_controller("bang-bang", DEFAULT_SPACECRAFT)
    with pytest.raises(SimulationError):
        slew(plant, controller, target, 5.0)


def test_non_finite_torque_raises():
    class Broken:
        name = "broken"
        needs_modal_state = False

        def plan(self, t0, measurement, target):
            pass

        def __call__(self, t, measurement):
            return math.nan

        def settings(self):
            return {}

    plant = MujocoPlant(DEFAULT_SPACECRAFT, Target(), -0.2, 0.0, 1e-3, n_segments=5)
    with pytest.raises(SimulationError, match="torque nan"):
        slew(plant, Broken(), Target(), SHORT_S)
