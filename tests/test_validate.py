"""A fast cross-validation: MuJoCo at N = 10 against the modal reference.

The thresholds of ``spaceslew validate`` hold at the default segment count N0 = 20. The
MuJoCo discretisation error falls as O(1/N^2) (tests/test_mjcf.py), so at N = 10 the
plant-to-plant differences it causes are expected about (N0/N)^2 = 4 times larger: the
fast variant uses the default thresholds scaled by that factor, and the same check code.
"""

import math

from spaceslew.models.mjcf import DEFAULT_N_SEGMENTS
from spaceslew.studies.validate import Thresholds, validate, validation_cases

N_FAST = 10
SCALE = (DEFAULT_N_SEGMENTS / N_FAST) ** 2
FAST = Thresholds(
    frequency_rel=Thresholds().frequency_rel * SCALE,
    hub_angle_deg=Thresholds().hub_angle_deg * SCALE,
    energy_rel=Thresholds().energy_rel * SCALE,
    settle_time_s=Thresholds().settle_time_s,
)


def test_fast_cross_validation_of_the_rest_to_rest_cases():
    cases = {k: v for k, v in validation_cases(duration_s=9.0).items() if k in ("fig3", "fig4")}
    report = validate(n_segments=N_FAST, cases=cases, limits=FAST)
    # At these slew rates both references (the paper's linear model and the rotating one)
    # must agree with MuJoCo: every row passes, informational ones included.
    failed = [(c.case, c.reference, c.quantity, c.value) for c in report.checks if not c.passed]
    assert report.passed and not failed, failed
    assert report.frequencies["modal_hz"][0] == 0.0
    assert math.isclose(report.frequencies["modal_hz"][1], 0.9995, rel_tol=1e-4)
