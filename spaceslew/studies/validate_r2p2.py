"""Cross-validation of the two R2P2 plants under the hardware flown.

The rigid plant (:class:`~spaceslew.r2p2.plants.RigidTwoBodyPlant`) is B with rigid
appendages, MuJoCo B flexible: the two are the same system only where B's flexibility does
not matter. So the cross-validation flies a stiffened B (:func:`stiffened`: the appendages'
flexural rigidity times :data:`STIFF_FACTOR`, every frequency 10 x higher, the flexible
response 100 x smaller), where the ideal plants agree to 1e-4 deg, and asks that the
hardware add no disagreement. Each case (the synchronised and the flexible-only slew) flies
on both plants with the ideal hardware and with ``hardware`` (``K`` seeds of the same sensor
noise when it is noisy, :mod:`spaceslew.studies.validate_noise`); the counted checks are:

- **B's attitude**: the worst seed's ``max |theta_B^mujoco - theta_B^rigid|`` against the
  ideal runs' own gap plus :attr:`R2P2Thresholds.hub_angle_deg`;
- **A's wheel**: the worst seed's ``max |wheel_mujoco - wheel_rigid|`` (rad/s, relative to
  A) against the ideal runs' own gap plus :attr:`R2P2Thresholds.wheel_rel` of the rigid
  run's peak speed;
- **settle time**: the worst seed's difference (``settles on neither plant`` passes, as in
  :func:`spaceslew.studies.validate.settle_row`).

Reported for information, the hardware's effect on each plant, ``D_p = x_p^hw -
x_p^ideal``, and the plants' difference in it. On the unstiffened B the counted rows
fail with docs/hardware.md's example hardware (measured at N = 2, flexible-only: B 0.067
deg apart against 0.020 deg ideal; 0.062 deg of it in the hardware's effect, against an
effect of 0.70 deg): the example's lag and latency leave the loop less damped, and B's
flexibility, which the rigid plant does not have, moves B more. That is a difference of
models, not of how the plants fly the hardware.

The elastic energy is not compared: the rigid plant has none.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from spaceslew.control.multibody import SCENARIOS
from spaceslew.params import DEFAULT_R2P2, IDEAL_HARDWARE, Hardware, R2P2Params
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import rigid_time
from spaceslew.sim.results import SlewResult
from spaceslew.studies.validate import Check, ValidationReport, settle_row
from spaceslew.studies.validate_noise import NOISE_SEEDS, is_noisy, seeded_hardware

__all__ = ["STIFF_FACTOR", "R2P2Thresholds", "compare_r2p2", "r2p2_cases", "stiffened",
           "validate_r2p2"]  # fmt: skip

#: s, each case runs this long after its rigid minimum time.
SETTLE_MARGIN_S = 3.0
#: The factor on B's flexural rigidity that makes B rigid to the plants' comparison.
STIFF_FACTOR = 100.0


def stiffened(params: R2P2Params, factor: float = STIFF_FACTOR) -> R2P2Params:
    """``params`` with B's appendages ``factor`` times stiffer (frequencies ``sqrt(factor)``
    times higher)."""
    return dataclasses.replace(params, flexural_rigidity_b=factor * params.flexural_rigidity_b)


@dataclass(frozen=True)
class R2P2Thresholds:
    """Pass limits of the two-body cross-validation.

    Attributes:
        hub_angle_deg: deg, what the hardware may add to the plants' gap in B's angle
            (the spacecraft's :class:`~spaceslew.studies.validate.Thresholds` limit).
        wheel_rel: what it may add to their gap in A's wheel speed, as a fraction of the
            peak speed.
        settle_time_s: s, |settle_mujoco - settle_rigid|.
    """

    hub_angle_deg: float = 0.01
    wheel_rel: float = 0.01
    settle_time_s: float = 0.1


def r2p2_cases(
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int | None = None,
    control_dt: float = 1e-3,
    angle_deg: float = 10.0,
) -> dict[str, R2P2Scenario]:
    """Both scenarios' rest-to-rest slews of B by ``angle_deg``, each run
    :data:`SETTLE_MARGIN_S` beyond its rigid minimum time."""
    cases = {}
    for name in SCENARIOS:
        base = R2P2Scenario(
            params=params,
            scenario=name,
            angle=math.radians(angle_deg),
            n_segments=n_segments,
            control_dt=control_dt,
        )
        cases[name] = base.with_(duration=rigid_time(base) + SETTLE_MARGIN_S)
    return cases


def compare_r2p2(
    case: str,
    ideal: dict[str, SlewResult],
    flown: dict[str, list[SlewResult]],
    limits: R2P2Thresholds,
) -> list[Check]:
    """The counted checks of one case (module docstring): ``ideal[plant]`` one run,
    ``flown[plant]`` one run per seed."""
    seeds = f" ({len(flown['mujoco'])} seeds)" if len(flown["mujoco"]) > 1 else ""
    checks = []
    for what, series, unit, allowance in (
        ("B's angle", "hub_angle", "deg", limits.hub_angle_deg),
        ("A's wheel speed", "wheel_speed", "rad/s", None),
    ):
        scale = math.degrees(1.0) if unit == "deg" else 1.0
        ideal_m, ideal_r = (scale * ideal[p].series[series] for p in ("mujoco", "rigid"))
        effect_gap = effect_size = gap = peak = 0.0
        for mujoco, rigid in zip(flown["mujoco"], flown["rigid"], strict=True):
            m, r = scale * mujoco.series[series], scale * rigid.series[series]
            effect_gap = max(effect_gap, float(np.max(np.abs((m - ideal_m) - (r - ideal_r)))))
            effect_size = max(effect_size, float(np.max(np.abs(r - ideal_r))))
            gap = max(gap, float(np.max(np.abs(m - r))))
            peak = max(peak, float(np.max(np.abs(r))))
        allowance = limits.wheel_rel * peak if allowance is None else allowance
        base = float(np.max(np.abs(ideal_m - ideal_r)))
        checks += [
            Check(case, f"{what} difference{seeds} (ideal hardware: {base:.3g} {unit})",
                  gap, base + allowance, unit, "rigid"),
            Check(case, f"hardware's effect on {what} (up to {effect_size:.3g} {unit}): "
                  f"plants' difference{seeds}", effect_gap, math.inf, unit, "rigid",
                  counted=False),
        ]  # fmt: skip
    settle = Check(case, *settle_row(flown["mujoco"], flown["rigid"]), limits.settle_time_s, "s",
                   "rigid")  # fmt: skip
    return [*checks, settle]


def validate_r2p2(
    hardware: Hardware,
    params: R2P2Params = DEFAULT_R2P2,
    n_segments: int | None = None,
    control_dt: float = 1e-3,
    seeds: int | None = None,
    limits: R2P2Thresholds = R2P2Thresholds(),
    cases: dict[str, R2P2Scenario] | None = None,
    progress: Callable[[str], None] | None = None,
    source: str | None = None,
) -> ValidationReport:
    """Fly every case of :func:`r2p2_cases` (or ``cases``) on both plants, ideal and with
    ``hardware`` (noisy sensors: ``seeds`` seeds, default :data:`NOISE_SEEDS`); the report's
    checks are :func:`compare_r2p2`'s (``source``: the file the hardware came from).
    ``params`` is flown as given: pass :func:`stiffened` ones for the counted comparison
    (module docstring)."""
    from spaceslew.r2p2.simulate import run

    cases = cases or r2p2_cases(params, n_segments, control_dt)
    flown_hardware = seeded_hardware(hardware, (seeds or NOISE_SEEDS) if is_noisy(hardware) else 1)
    report = ValidationReport(
        n_segments=n_segments,
        hardware=hardware.to_dict(),
        spacecraft_file=source,
        seeds=[h.sensors.seed for h in flown_hardware],
    )
    plants = ("mujoco", "rigid")
    for name, case in cases.items():
        if progress:
            progress(name)
        ideal = {p: run(case.with_(plant=p, hardware=IDEAL_HARDWARE)) for p in plants}
        flown = {p: [run(case.with_(plant=p, hardware=h)) for h in flown_hardware] for p in plants}
        report.checks += compare_r2p2(name, ideal, flown, limits)
    return report
