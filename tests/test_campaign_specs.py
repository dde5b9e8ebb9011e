"""A property over the whole key space of campaign specs: every spec hypothesis draws
(the [campaign] keys, the spacecraft, the three hardware tables, the laws' settings and
dispersions of every dispersible parameter, plausible and absurd values alike) is either
refused in one line before any run, or runs with plausible rows: one per run, every
metric finite, the torque never above the actuator's limit, energies and times never
negative, and a run that fails says why in its status.

``SPACESLEW_SPEC_EXAMPLES`` sets the number of examples (default 8 here;
``scripts/hostile_campaign.py`` runs more)."""

from __future__ import annotations

import math
import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spaceslew.control.registry import LAWS
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.studies.campaign import check_campaign, run_chunk
from spaceslew.studies.campaign_spec import (
    _HARDWARE_FLOATS,
    _SPACECRAFT_FLOATS,
    INITIAL_STATE,
    spec_from_document,
)

EXAMPLES = int(os.environ.get("SPACESLEW_SPEC_EXAMPLES", "8"))
#: The longest run drawn (s) and most runs: each example stays about a second.
MAX_DURATION_S = 2.0
MAX_SAMPLES = 2
ABSURD = st.sampled_from([0.0, -1.0, 1e-15, 1e12, 1e300, -1e300, float("inf"), "x", True])


def _scaled(nominal: float) -> st.SearchStrategy:
    plausible = st.floats(0.3, 3.0).map(lambda f: nominal * f if nominal else f * 1e-3)
    return _mostly(plausible)


def _mostly(plausible: st.SearchStrategy) -> st.SearchStrategy:
    """``plausible`` seven times in eight, else an absurd value."""
    return st.sampled_from([plausible] * 7 + [ABSURD]).flatmap(lambda strategy: strategy)


HARDWARE_VALUES = {
    "structure": {"damping_ratio": _mostly(st.floats(0.0, 0.2))},
    "actuator": {
        "wheel_inertia": _mostly(st.floats(0.0, 0.1)),
        "max_wheel_speed": _mostly(st.floats(0.0, 600.0)),
        "initial_wheel_speed": _mostly(st.floats(-50.0, 50.0)),
        "max_torque_rate": _mostly(st.floats(0.0, 100.0)),
        "motor_time_constant": _mostly(st.floats(0.0, 0.1)),
        "torque_quantum": _mostly(st.floats(0.0, 0.5)),
        "deadband": _mostly(st.floats(0.0, 0.5)),
    },
    "sensors": {
        "sample_period": st.sampled_from([0.0, 0.001, 0.002, 0.01, 0.0015, 0.2, 100.0]),
        "delay_samples": st.one_of(st.integers(0, 3), st.sampled_from([-1, 10**6, 0.5])),
        "attitude_noise": _mostly(st.floats(0.0, 1e-4)),
        "attitude_quantum": _mostly(st.floats(0.0, 1e-4)),
        "gyro_angle_random_walk": _mostly(st.floats(0.0, 1e-5)),
        "gyro_bias": _mostly(st.floats(-1e-5, 1e-5)),
        "gyro_bias_instability": _mostly(st.floats(0.0, 1e-5)),
        "seed": st.integers(0, 2**31),
    },
}


@st.composite
def dispersion(draw) -> dict:
    entry = {"kind": draw(st.sampled_from(["uniform", "normal", "truncnormal", "gamma"]))}
    key = draw(st.sampled_from(["relative", "absolute", "relative", "both"]))
    spread = draw(st.one_of(st.floats(0.0, 0.5), st.sampled_from([-0.1, 1.0, 5.0, 1e-5])))
    if key == "both":
        entry |= {"relative": spread, "absolute": spread}
    else:
        entry[key] = spread
    if draw(st.booleans()) and entry["kind"] == "truncnormal":
        entry["clip"] = draw(st.sampled_from([0.5, 2.0, 3.0, -1.0]))
    return entry


@st.composite
def campaign_document(draw) -> dict:
    laws = draw(st.lists(st.sampled_from(sorted(LAWS)), min_size=1, max_size=2))
    campaign = {
        "samples": draw(st.one_of(st.integers(1, MAX_SAMPLES), st.sampled_from([0, -3, 1.5]))),
        "seed": draw(st.integers(0, 2**32)),
        "plant": draw(st.sampled_from(["modal", "modal", "modal", "mujoco", "rigid"])),
        "law": laws if len(laws) > 1 else laws[0],
        "duration": draw(st.one_of(st.floats(0.3, MAX_DURATION_S), st.just(-1.0))),
    }
    optional = {
        "angle_deg": st.one_of(st.floats(-40.0, 40.0), st.just(0.0)),
        "initial_error_rate_deg_s": st.floats(-2.0, 2.0),
        "target_accel_deg_s2": st.one_of(st.floats(-1.0, 1.0), st.just(1e6)),
        "n_segments": st.sampled_from([2, 3, 0]),
        "control_dt": st.sampled_from([1e-3, 2e-3, 5e-4, 0.2, 0.0]),
        "modal_method": st.sampled_from(["zoh", "rk4", "euler"]),
        "chunk": st.sampled_from([1, 2, 0]),
    }
    for key in draw(st.lists(st.sampled_from(sorted(optional)), unique=True, max_size=4)):
        campaign[key] = draw(optional[key])
    if draw(st.sampled_from([False] * 19 + [True])):
        campaign["colour"] = "red"  # an unknown key, now and then
    document: dict = {"campaign": campaign}
    names = draw(st.lists(st.sampled_from(_SPACECRAFT_FLOATS), unique=True, max_size=3))
    if names:
        document["spacecraft"] = {n: draw(_scaled(getattr(DEFAULT_SPACECRAFT, n))) for n in names}
    for table, values in HARDWARE_VALUES.items():
        keys = draw(st.lists(st.sampled_from(sorted(values)), unique=True, max_size=3))
        if keys:
            document[table] = {k: draw(values[k]) for k in keys}
    settings_keys = sorted({k for law in laws for k in LAWS[law].settings})
    if settings_keys and draw(st.booleans()):
        key = draw(st.sampled_from(settings_keys))
        document["settings"] = {key: draw(_mostly(st.floats(0.05, 2.0)))}
    dispersible = sorted((*_SPACECRAFT_FLOATS, *_HARDWARE_FLOATS, *INITIAL_STATE, "hub_mass"))
    chosen = draw(st.lists(st.sampled_from(dispersible), unique=True, max_size=4))
    if chosen:
        document["dispersions"] = {name: draw(dispersion()) for name in chosen}
    return document


def check_rows(spec, law: str, rows) -> None:
    """Plausible rows: one per run, every metric finite, |torque| <= u0, no negative
    energy or time, and a failed run's status saying why."""
    assert len(rows) == spec.samples and list(rows["index"]) == list(range(spec.samples))
    for _, row in rows.iterrows():
        assert isinstance(row["status"], str) and row["status"], row
        if row["status"] != "ok":
            continue
        for key in ("t_rigid", "final_elastic_energy", "max_elastic_energy", "peak_torque"):
            value = row[key]
            assert value is not None and math.isfinite(value) and value >= 0.0, (key, row)
        assert math.isfinite(row["final_error_deg"]), row
        u0 = spec.spacecraft_of({p: row[p] for p in spec.parameters}).max_torque
        assert row["peak_torque"] <= u0 * (1 + 1e-9), (row["peak_torque"], u0)
        settle = row["settle_time"]
        assert settle is None or np.isnan(settle) or 0.0 <= settle <= spec.duration + 1e-9


def refused_in_one_line(exc: ParameterError) -> None:
    text = str(exc)
    assert "\n" not in text and 0 < len(text) < 1000, text


def check_document(document: dict) -> str:
    """Refused in one line, or run with plausible rows: what happened."""
    try:
        spec = spec_from_document(document)
        check_campaign(spec)
    except ParameterError as exc:
        refused_in_one_line(exc)
        return "refused"
    for law in spec.laws:
        rows, _ = run_chunk(spec, law, 0, spec.samples, spec.duration)
        check_rows(spec, law, rows)
    return "ran"


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(campaign_document())
def test_every_spec_is_refused_in_one_line_or_runs_with_plausible_rows(document):
    check_document(document)
