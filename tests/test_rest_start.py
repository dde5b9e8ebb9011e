"""Rest-to-rest laws: the true start must be at rest; a measured rate within
the settling tolerance (a gyro's noise at rest) is planned as rest; in a batch, one run's
refusal fails that run alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spaceslew.control.base import REST_RATE_TOL, Measurement, Target
from spaceslew.control.batch import build_batch_controller
from spaceslew.control.registry import LAWS, build_controller, law_names
from spaceslew.errors import NotAtRestError, ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run

REST_LAWS = [law for law in law_names() if LAWS[law].rest_to_rest]


@pytest.mark.parametrize("law", REST_LAWS)
def test_a_start_that_is_not_at_rest_is_refused_before_the_run(law: str) -> None:
    """Even within the measured-rate tolerance: the scenario knows its true start."""
    moving = rest_to_rest(15.0, plant="modal", law=law, settings={})
    moving = moving.with_(initial_error_rate=0.5 * REST_RATE_TOL)
    with pytest.raises(ParameterError, match="initial error rate must be 0 rad/s"):
        run(moving)


def test_one_run_refusing_to_start_fails_alone_in_a_batch() -> None:
    law = build_batch_controller("tracked-time-optimal", [DEFAULT_SPACECRAFT] * 3, [{}] * 3, 1e-3)
    rates = np.array([0.0, 0.5 * REST_RATE_TOL, 2.0 * REST_RATE_TOL])
    law.plan(0.0, Measurement(np.full(3, -math.radians(15.0)), rates), Target())
    assert list(law.failures) == [2] and "measured initial error rate" in law.failures[2]
    torque = law(0.0, Measurement(np.full(3, -math.radians(15.0)), np.zeros(3)))
    assert torque[2] == 0.0 and torque[0] == torque[1] != 0.0  # run 1 planned as rest
    single = build_controller("tracked-time-optimal", DEFAULT_SPACECRAFT, {}, 1e-3)
    with pytest.raises(NotAtRestError):  # a single run is refused outright
        single.plan(0.0, Measurement(-0.26, 2.0 * REST_RATE_TOL), Target())


def test_a_campaign_of_a_rest_to_rest_law_with_a_moving_start_is_refused() -> None:
    from spaceslew.studies.campaign_spec import spec_from_document

    campaign = {"samples": 4, "law": "tracked-time-optimal", "plant": "modal"}
    spread = {"initial_error_rate": {"kind": "uniform", "absolute": 1e-4}}
    with pytest.raises(ParameterError, match="rest-to-rest"):
        spec_from_document({"campaign": campaign, "dispersions": spread})
    with pytest.raises(ParameterError, match="rest-to-rest"):
        spec_from_document({"campaign": campaign | {"initial_error_rate_deg_s": 0.01}})
    assert spec_from_document({"campaign": campaign}).laws == ("tracked-time-optimal",)
