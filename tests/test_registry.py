"""Every fact about a law is in its registry entry, and the entry tells the truth.

In the manner of python-control's ``kwargs_test.py``: a law's settings are the keywords of
the signature that takes them, every one is accepted with its documented default, and a
key outside them is refused. The facts (``closed_loop``, ``rest_to_rest``,
``needs_modal_state``) are checked against what the built controller does.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

from spaceslew.control.base import Measurement, ModalMeasurement, Target
from spaceslew.control.registry import LAWS, build_controller, law_names
from spaceslew.control.rigid import rest_to_rest_time
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT

ROOT = Path(__file__).resolve().parent.parent
DT_S = 2e-3
SLEW = math.radians(15.0)


@pytest.fixture(autouse=True)
def _one_blas_thread():
    """The design spacecraft's modal models: one BLAS thread (a threaded eigensolve on a
    busy 2-core machine is many times slower)."""
    with threadpool_limits(1):
        yield


@pytest.mark.parametrize("law", law_names())
def test_settings_are_the_keywords_of_the_signature_with_their_defaults(law: str) -> None:
    entry = LAWS[law]
    if entry.settings and not entry.defaults:  # settings listed by hand: no defaults
        assert law == "adaptive-time-optimal"
        return
    assert set(entry.defaults) == entry.settings
    plain = build_controller(law, DEFAULT_SPACECRAFT, {}, DT_S).settings()
    explicit = build_controller(law, DEFAULT_SPACECRAFT, dict(entry.defaults), DT_S).settings()
    assert explicit == plain, f"{law}: a default in its signature is not the one it uses"
    with pytest.raises(ParameterError, match="takes no setting"):
        build_controller(law, DEFAULT_SPACECRAFT, {"no_such_setting": 1.0}, DT_S)


def _measurement(law: str, angle: float, rate: float) -> Measurement:
    if not LAWS[law].needs_modal_state:
        return Measurement(angle, rate)
    root = math.sqrt(DEFAULT_SPACECRAFT.total_inertia)
    return ModalMeasurement(angle, rate, (root * angle, 0.0), (root * rate, 0.0))


def _flown(law: str, steps: int):
    """The law after ``steps`` control periods of a rigid-body slew of 15 deg, and the
    state (rad, rad/s) it is at."""
    controller = build_controller(law, DEFAULT_SPACECRAFT, {}, DT_S)
    inertia = DEFAULT_SPACECRAFT.total_inertia
    angle, rate = -SLEW, 0.0
    controller.plan(0.0, _measurement(law, angle, rate), Target())
    for k in range(steps):
        u = float(controller(k * DT_S, _measurement(law, angle, rate)))
        angle += (rate + 0.5 * u / inertia * DT_S) * DT_S
        rate += u / inertia * DT_S
    return controller, angle, rate


@pytest.mark.parametrize("law", law_names())
def test_a_closed_loop_law_answers_a_different_measurement_and_an_open_loop_one_does_not(
    law: str,
) -> None:
    """Three quarters through the slew (past the adaptive law's identification bang), the
    same law at the same instant is handed its state and the mirrored state (-e, -e_dot)."""
    t_rigid = rest_to_rest_time(
        SLEW, DEFAULT_SPACECRAFT.total_inertia, DEFAULT_SPACECRAFT.max_torque
    )
    steps = round(0.75 * t_rigid / DT_S)
    controller, angle, rate = _flown(law, steps)
    twin = copy.deepcopy(controller)
    t = steps * DT_S
    true = float(controller(t, _measurement(law, angle, rate)))
    off = float(twin(t, _measurement(law, -angle, -rate)))
    assert (true != off) == LAWS[law].closed_loop, (law, true, off)


def test_a_user_law_entry_reads_its_facts_and_defaults_from_the_class() -> None:
    from spaceslew.control.registry import law_entry

    entry = law_entry(f"{ROOT / 'examples' / 'my_law.py'}:PD")
    assert entry.closed_loop and not entry.rest_to_rest and not entry.needs_modal_state
    assert dict(entry.defaults) == {"bandwidth": 1.5, "damping_ratio": 0.9}
