"""The control laws on an exact rigid body: manoeuvre times and the checks of eqs (37)-(48).

Prints one JSON object. Uses the rigid-body helper of the tests (``tests/rigid_plant.py``:
``I theta_ddot = u`` stepped exactly under a zero-order hold) and the default
spacecraft's total inertia and torque limit. "Manoeuvre time" is the first time after
which |e| <= 0.05 deg and |e_dot| <= 0.05 deg/s hold to the end of the run.

    python scripts/control_law_study.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from rigid_plant import manoeuvre_time, sign_changes, simulate  # noqa: E402

from spaceslew.control.base import Target  # noqa: E402
from spaceslew.control.rigid import BangBang, minimum_time, rest_to_rest_time  # noqa: E402
from spaceslew.control.smooth import (  # noqa: E402
    FIG3_SETTINGS,
    FIG4_SETTINGS,
    TANH_UNITS,
    SmoothSlew,
)
from spaceslew.control.tracking import (  # noqa: E402
    equivalent_rest_angle,
    parabolic_sign,
    rise_corrected_rest_angle,
    steady_state_error,
)
from spaceslew.params import DEFAULT_SPACECRAFT  # noqa: E402

INERTIA = DEFAULT_SPACECRAFT.total_inertia  # kg*m^2
U0 = DEFAULT_SPACECRAFT.max_torque  # N*m
DT = 1e-3  # s, 1 kHz control
SLEW = -math.radians(15.0)  # rad, Figs 3-4
# Fig 6: e0 = -57.3 deg, e_dot0 = 2 deg/s, target acceleration 5 deg/s^2.
E0, RATE0, ACCEL = -math.radians(57.3), math.radians(2.0), math.radians(5.0)
A = INERTIA * ACCEL  # N*m, target torque
#: Law (20) settings for (48) in deg: wide smoothing and a deadband so 1 kHz is stable.
DEG_TRACKING = {"T1": 0.35, "alpha": 0.5, "beta": 0.5, "phi": 1.0}


def _row(controller, target, e0, e_dot0, dt, duration, t_ref) -> dict:
    run = simulate(controller, target, e0, e_dot0, INERTIA, dt, duration)
    t_man = manoeuvre_time(run)
    return {
        "control_step_s": dt,
        "manoeuvre_time_s": t_man,
        "ratio_to_t_min": None if t_man is None else t_man / t_ref,
        "peak_torque": float(np.abs(run.torque).max()),
        "sign_changes": sign_changes(run.torque, threshold=1e-3 * U0),
        "final_error_deg": math.degrees(run.error[-1]),
    }


def rest_to_rest() -> dict:
    """15 deg rest-to-rest: bang-bang and the smooth law with the Fig 3 and 4 settings."""
    t_min = rest_to_rest_time(SLEW, INERTIA, U0)
    rows = {}
    for name, step in (("pointwise", None), ("sampled", DT)):
        bang = BangBang(INERTIA, U0, control_dt=step)
        rows[f"bang-bang {name}"] = _row(bang, Target(), SLEW, 0.0, DT, 6.0, t_min)
    for fig, settings in (("fig3", FIG3_SETTINGS), ("fig4", FIG4_SETTINGS)):
        for unit in sorted(TANH_UNITS, reverse=True):
            smooth = SmoothSlew(INERTIA, U0, **settings, tanh_unit=unit)
            row = _row(smooth, Target(), SLEW, 0.0, DT, 30.0, t_min)
            row["max_stable_step_s"] = smooth.max_stable_step()
            rows[f"smooth {fig} {unit}"] = row
            if smooth.max_stable_step() < DT:  # again, sampled below the stability limit
                fine = 0.4 * smooth.max_stable_step()
                rows[f"smooth {fig} {unit} fine"] = _row(
                    smooth, Target(), SLEW, 0.0, fine, 4.0, t_min
                )
    return {"t_min_s": t_min, "laws": rows}


class _LineStudy(SmoothSlew):
    """The smooth law with e_switch of the line = (43) - factor * s_switch (eq 47 study)."""

    def __init__(self, factor: float, **settings: float) -> None:
        super().__init__(INERTIA, U0, **settings)
        self.factor = factor

    def _plan(self, e0: float, e_dot0: float) -> None:
        super()._plan(e0, e_dot0)
        self._use_line(self.switch_angle - self.factor * self.switch_offset)


def eq47_variants(settings: dict) -> dict:
    """Where law (44) changes sign, and the manoeuvre time, for (47) as derived (factor
    1), as printed (factor (u0 - a sgn(s_p0))/u0) and left out (factor 0)."""
    sign = parabolic_sign(E0, RATE0, A, INERTIA, U0)
    t_min = minimum_time(E0, RATE0, INERTIA, U0, A)
    out = {}
    for name, factor in (("derived", 1.0), ("printed", (U0 - A * sign) / U0), ("none", 0.0)):
        controller = _LineStudy(factor, **settings)
        run = simulate(controller, Target(acceleration=ACCEL), E0, RATE0, INERTIA, DT, 40.0)
        k = int(np.flatnonzero(np.diff(np.sign(run.torque[1:])))[0] + 1)
        t_man = manoeuvre_time(run)
        out[name] = {
            "sign_change_at_deg": math.degrees(run.error[k]),
            "eq43_switch_deg": math.degrees(controller.switch_angle),
            "manoeuvre_time_s": t_man,
            "ratio_to_t_min": None if t_man is None else t_man / t_min,
        }
    return out


def eq37_rest_angles() -> dict:
    """e_hat0 of the Fig 6 case: derived (target unramped), printed (37), no rise (28)."""
    T1 = FIG3_SETTINGS["T1"]
    sign = parabolic_sign(E0, RATE0, A, INERTIA, U0)
    driving = U0 * sign + A
    printed = (
        E0 + T1 * RATE0 / 2 + INERTIA * RATE0**2 / (2 * driving) - driving * T1**2 / (40 * INERTIA)
    )
    return {
        "derived_deg": math.degrees(
            rise_corrected_rest_angle(E0, RATE0, -U0 * sign, INERTIA, T1, A)
        ),
        "printed_37_deg": math.degrees(printed),
        "without_rise_28_deg": math.degrees(
            equivalent_rest_angle(E0, RATE0, -U0 * sign - A, INERTIA)
        ),
    }


def eq48_steady_errors() -> dict:
    """Law (20) on the Fig 6 target: simulated steady error against (48)."""
    out = {}
    for unit, settings, dt, duration in (
        ("rad", FIG3_SETTINGS, 5e-3, 90.0),
        ("deg", DEG_TRACKING, DT, 25.0),
    ):
        controller = SmoothSlew(INERTIA, U0, **settings, tanh_unit=unit, feedforward=False)
        run = simulate(controller, Target(acceleration=ACCEL), E0, RATE0, INERTIA, dt, duration)
        expected = steady_state_error(settings["alpha"], A, U0, TANH_UNITS[unit])
        out[unit] = {
            "settings": settings,
            "eq48_deg": math.degrees(expected),
            "simulated_deg": math.degrees(run.error[-1]),
            "relative_difference": float(run.error[-1] / expected - 1),
        }
    return out


def main() -> None:
    fig6 = {
        "target_torque": A,
        "t_min_s": minimum_time(E0, RATE0, INERTIA, U0, A),
        "rest_angle_eq37": eq37_rest_angles(),
        "eq47_fig3_rad": eq47_variants(FIG3_SETTINGS),
        "eq47_alpha_0.99_rad": eq47_variants(FIG3_SETTINGS | {"alpha": 0.99}),
        "eq48": eq48_steady_errors(),
    }
    print(json.dumps({"rest_to_rest_15deg": rest_to_rest(), "fig6": fig6}, indent=1))


if __name__ == "__main__":
    main()
