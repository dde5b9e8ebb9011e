"""Adding a law is its class plus one registry entry: a law registered here, and nowhere
else, runs through ``compare``, a campaign, the batch = scalar test, the registry's facts
and the law contract tests, with no other file touched."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import test_batch_laws
import test_contracts
import test_registry
from threadpoolctl import threadpool_limits

from spaceslew.control.base import ErrorFeedback, keyword_defaults
from spaceslew.control.registry import LAWS, Law
from spaceslew.sim.scenario import rest_to_rest
from spaceslew.sim.simulate import run
from spaceslew.studies.campaign import run_campaign
from spaceslew.studies.campaign_spec import spec_from_document
from spaceslew.studies.compare import Entry, compare

EXTRA = "pd-extra"


class ExtraPD(ErrorFeedback):
    """``u = sat_u0(-I w^2 e - 2 zeta I w e_dot)``: a PD law on the rigid inertia, of
    bandwidth ``w`` (rad/s) and damping ratio ``zeta``; numpy arithmetic, so it runs a
    batch of ``(nsim,)`` arrays as it runs one run."""

    name = EXTRA

    def __init__(
        self, inertia: float, max_torque: float, bandwidth: float = 1.0, damping: float = 0.9
    ) -> None:
        super().__init__(inertia, max_torque)
        self.bandwidth, self.damping = bandwidth, damping

    def _plan(self, e0: float, e_dot0: float) -> None:
        pass

    def _torque(self, tau: float, e: float, e_dot: float) -> float:
        w, i = self.bandwidth, self.inertia
        command = -i * w**2 * e - 2.0 * self.damping * i * w * e_dot
        return np.clip(command, -self.max_torque, self.max_torque)  # type: ignore[no-any-return]

    def settings(self) -> dict[str, float | str | bool]:
        return super().settings() | {"bandwidth": self.bandwidth, "damping": self.damping}


def _build(design, settings, control_dt, sensors=None):
    return ExtraPD(design.total_inertia, design.max_torque, **settings)


@pytest.fixture
def extra_law(monkeypatch):
    """The law's one registry entry, for this test only."""
    defaults = keyword_defaults(ExtraPD, "inertia", "max_torque")
    monkeypatch.setitem(LAWS, EXTRA, Law(_build, frozenset(defaults), "arrays", defaults=defaults))
    with threadpool_limits(1):
        yield EXTRA


def test_an_extra_law_passes_the_law_tests(extra_law, tmp_path) -> None:
    test_registry.test_settings_are_the_keywords_of_the_signature_with_their_defaults(extra_law)
    test_registry.test_a_closed_loop_law_answers_a_different_measurement_and_an_open_loop_one_does_not(
        extra_law
    )
    test_contracts.test_hub_only_laws_say_so(extra_law)
    test_contracts.test_settings_round_trip_through_a_settings_file(extra_law, tmp_path)
    for plant in test_contracts.PLANTS:
        runs = (extra_law, plant, test_contracts._run(extra_law, plant))
        runs += (test_contracts._run(extra_law, plant),)
        test_contracts.test_command_is_within_the_torque_limit(runs)
        test_contracts.test_same_inputs_give_bit_identical_runs(runs)
    test_batch_laws.test_batch_agrees_with_scalar_runs(extra_law)


def test_an_extra_law_runs_in_compare_and_in_a_campaign(extra_law, tmp_path) -> None:
    base = rest_to_rest(15.0, plant="modal", control_dt=2e-3, duration=8.0)
    rows, _ = compare(
        base, [Entry("bang-bang", "bang-bang"), Entry(EXTRA, EXTRA)], workers=1, progress=False
    )
    assert rows[1].settle_time_ratio is not None and rows[1].settle_time_ratio > 1.0
    campaign = {"samples": 4, "seed": 3, "plant": "modal", "law": EXTRA, "angle_deg": 15.0}
    campaign |= {"duration": 1.0, "chunk": 4}
    spread = {"hub_inertia": {"kind": "uniform", "relative": 0.1}}
    spec = spec_from_document(
        {"campaign": campaign, "settings": {"bandwidth": 1.2}, "dispersions": spread}
    )
    run_campaign(spec, tmp_path / "campaign", progress=False)
    table = pd.read_parquet(tmp_path / "campaign" / "runs.parquet")
    assert (table["status"] == "ok").all() and len(table) == 4
    alone = run(spec.scenario(2, EXTRA, 1.0)).metrics()
    for key in ("peak_torque", "max_elastic_energy"):
        assert math.isclose(table.iloc[2][key], alone[key], rel_tol=1e-9, abs_tol=1e-12)
