"""Every registered law evaluated as a batch agrees with the same law run by run.

Each run is a rigid body ``I e_ddot = u - a`` (exact under the held torque) driven in
closed loop by its own scalar controller; the batch controller then sees the stacked
measurements of all runs at every step and must give every run's scalar torque to
1e-12 u0 (the same IEEE operations, element by element: in practice bit-identical, up
to one ulp where numpy's and libm's tanh differ).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.control.batch import (
    GroupedBatch,
    LoopedBatch,
    build_batch_controller,
    merged_settings,
)
from spaceslew.control.registry import LAWS, build_controller, law_names, takes_smooth_settings
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT

DT_S = 1e-3
N_STEPS = 400
#: A second design spacecraft: a "shared-design" law batches its runs apart.
SOFT = replace(DEFAULT_SPACECRAFT, flexural_rigidity=15.0)


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """The modal models of the shaped laws' designs: one BLAS thread (a threaded
    eigensolve on a busy 2-core machine is ~50 times slower)."""
    with threadpool_limits(1):
        yield


def _runs(law: str, n: int) -> tuple[list, list, list]:
    """Per-run designs, settings and (e0, e_dot0, target acceleration)."""
    rng = np.random.default_rng(12)
    kind = LAWS[law].batch
    designs, settings, starts = [], [], []
    for i in range(n):
        design = SOFT if kind == "shared-design" and i % 2 else DEFAULT_SPACECRAFT
        if kind == "arrays":
            design = replace(
                DEFAULT_SPACECRAFT,
                hub_inertia=10.0 * (1 + 0.2 * rng.uniform(-1, 1)),
                max_torque=5.0 * (1 + 0.2 * rng.uniform(-1, 1)),
            )
        designs.append(design)
        run_settings = {}
        if takes_smooth_settings(law):
            run_settings = {"T1": 0.2 + 0.05 * i, "alpha": 0.9 + 0.005 * i}
        settings.append(run_settings)
        accel = 0.0 if i % 3 == 0 else math.radians(rng.uniform(-2.0, 2.0))
        e0 = math.radians((-1) ** i * rng.uniform(5, 20))
        e_dot0 = math.radians(rng.uniform(-1, 1))
        if LAWS[law].rest_to_rest:  # it refuses an initial rate or a moving target
            accel = e_dot0 = 0.0
        starts.append((e0, e_dot0, accel))
    return designs, settings, starts


def _measure(law: str, angle: float, rate: float, inertia: float) -> Measurement:
    if not LAWS[law].needs_modal_state:
        return Measurement(angle, rate)
    root = math.sqrt(inertia)
    return ModalMeasurement(angle, rate, (root * angle, 0.0), (root * rate, 0.0))


def _scalar_runs(law, designs, settings, starts):
    """(angles, rates, torques), each (N_STEPS, nsim), of every run alone."""
    n = len(designs)
    angles, rates, torques = (np.empty((N_STEPS, n)) for _ in range(3))
    for i, (design, run_settings, (e0, e_dot0, accel)) in enumerate(
        zip(designs, settings, starts, strict=True)
    ):
        controller = build_controller(law, design, run_settings, DT_S)
        target = Target(acceleration=accel)
        inertia = design.total_inertia
        angle, rate = e0, e_dot0  # target at 0 rad, 0 rad/s at t = 0
        controller.plan(0.0, _measure(law, angle, rate, inertia), target)
        for k in range(N_STEPS):
            u = float(controller(k * DT_S, _measure(law, angle, rate, inertia)))
            angles[k, i], rates[k, i], torques[k, i] = angle, rate, u
            accel_body = u / inertia
            angle += (rate + 0.5 * accel_body * DT_S) * DT_S
            rate += accel_body * DT_S
    return angles, rates, torques


def _batch_measurement(law, angle, rate, inertia):
    if not LAWS[law].needs_modal_state:
        return Measurement(angle, rate)
    root = np.sqrt(inertia)
    zeros = np.zeros_like(angle)
    eta = np.column_stack([root * angle, zeros])
    return ModalMeasurement(angle, rate, eta, np.column_stack([root * rate, zeros]))


@pytest.mark.parametrize("law", law_names())
def test_batch_agrees_with_scalar_runs(law: str) -> None:
    n = 3 if LAWS[law].rest_to_rest or LAWS[law].needs_modal_state else 8  # costly plans
    designs, settings, starts = _runs(law, n)
    angles, rates, torques = _scalar_runs(law, designs, settings, starts)
    batch = build_batch_controller(law, designs, settings, DT_S)
    assert isinstance(batch, LoopedBatch) == (LAWS[law].batch == "looped")
    inertia = np.array([d.total_inertia for d in designs])
    e0, e_dot0, accel = (np.array(column) for column in zip(*starts, strict=True))
    batch.plan(0.0, _batch_measurement(law, e0, e_dot0, inertia), Target(acceleration=accel))
    u0 = np.array([d.max_torque for d in designs])
    for k in range(N_STEPS):
        u = batch(k * DT_S, _batch_measurement(law, angles[k], rates[k], inertia))
        assert u.shape == (n,)
        np.testing.assert_array_less(np.abs(u - torques[k]), 1e-12 * u0 + 1e-300)
    assert np.ptp(torques[1:], axis=1).min() > 0.0  # the runs really differ


@pytest.mark.parametrize("law", ["bang-bang", "smooth", "zvd"])
def test_batch_of_one_is_the_scalar_run(law: str) -> None:
    designs, settings, starts = _runs(law, 1)
    angles, rates, torques = _scalar_runs(law, designs, settings, starts)
    batch = build_batch_controller(law, designs, settings, DT_S)
    e0, e_dot0, accel = (np.array([v]) for v in starts[0])
    batch.plan(0.0, Measurement(e0, e_dot0), Target(acceleration=accel))
    for k in range(N_STEPS):
        u = batch(k * DT_S, Measurement(angles[k], rates[k]))
        assert abs(u[0] - torques[k, 0]) <= 1e-12 * designs[0].max_torque


def test_a_shared_design_law_batches_each_design_apart() -> None:
    designs = [DEFAULT_SPACECRAFT, SOFT, DEFAULT_SPACECRAFT]
    batch = build_batch_controller("zv", designs, [{}] * 3, DT_S)
    assert isinstance(batch, GroupedBatch)
    assert [rows.tolist() for rows, _ in batch.groups] == [[0, 2], [1]]


def test_merged_settings_refuses_differing_keys_and_strings() -> None:
    with pytest.raises(ParameterError, match="same keys"):
        merged_settings([{"T1": 0.3}, {}])
    with pytest.raises(ParameterError, match="tanh_unit"):
        merged_settings([{"tanh_unit": "rad"}, {"tanh_unit": "deg"}])
    merged = merged_settings([{"T1": 0.3, "phi": 0.0}, {"T1": 0.4, "phi": 0.0}])
    assert merged["phi"] == 0.0 and merged["T1"].tolist() == [0.3, 0.4]


def test_batch_refuses_a_bad_run_by_index() -> None:
    with pytest.raises(ParameterError, match=r"alpha\[1\]"):
        build_batch_controller(
            "smooth", [DEFAULT_SPACECRAFT] * 2, [{"alpha": 0.9}, {"alpha": 1.5}], DT_S
        )
