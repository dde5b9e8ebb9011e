"""Cross-validation at the default model: MuJoCo (default N, per-hinge springs) against
the modal references, at the default thresholds of ``spaceslew validate``.

The rest-to-rest cases (Fig 3, Fig 4) run here at their full default length; the Fig 6
tracking case (40 s) is left to ``spaceslew validate`` and ``scripts/segment_study.py
--validate`` (models/README.md, "Segment count"), which also show that the budget fails
at the next smaller counts, so these checks can fail.
"""

import math

from spaceslew.models.mjcf import DEFAULT_CALIBRATION, DEFAULT_N_SEGMENTS
from spaceslew.studies.validate import validate, validation_cases


def test_rest_to_rest_cases_pass_at_the_default_model():
    cases = {k: v for k, v in validation_cases().items() if k in ("fig3", "fig4")}
    report = validate(cases=cases)
    # At these slew rates both references (the paper's linear model and the rotating one)
    # must agree with MuJoCo: every row passes, informational ones included.
    failed = [(c.case, c.reference, c.quantity, c.value) for c in report.checks if not c.passed]
    assert report.passed and not failed, failed
    assert report.n_segments == DEFAULT_N_SEGMENTS
    assert report.calibration is not None and report.calibration["method"] == DEFAULT_CALIBRATION
    assert report.frequencies["modal_hz"][0] == 0.0
    assert math.isclose(report.frequencies["modal_hz"][1], 0.9995, rel_tol=1e-4)
