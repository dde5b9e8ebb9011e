"""Cross-validation: the same controller on the MuJoCo and the modal plant.

For each case (the paper's Fig 3 and Fig 4 15-deg rest-to-rest slews and the Fig 6
accelerating target) MuJoCo and the modal reference run the same scenario; the report
compares

- the antisymmetric natural frequencies (linearised MuJoCo vs finite elements),
- the largest hub-angle difference over the run,
- the settle times,
- the elastic energy, sample by sample, where the modal reference holds more than
  :data:`ENERGY_FLOOR_J` (below it the relative difference of two nearly-quiescent
  structures says nothing about the model).

Each comparison has a threshold; the report passes only if every counted one does.

Two references. The paper's model (plant ``"modal"``) is linear: it omits the effect of
the slew rate Omega on the rotating appendages (centrifugal stiffening and in-plane
softening, of relative size (Omega/omega_1)^2), which MuJoCo's multibody dynamics
contains. For the 15-deg slews (Omega <= 0.2 rad/s, omega_1 = 6.28 rad/s) that is 1e-3
and both references agree with MuJoCo; the Fig 6 target drives the hub to 1.4 rad/s,
where the linear model is 0.09 deg and 100 % in energy away from MuJoCo whatever the
segment count, while the rotating reference (``"modal-rotating"``,
:mod:`spaceslew.reference.rotating`: the same modes plus the first-order rate terms) agrees
to 0.0013 deg and 2 %. The counted checks use ``reference`` (default: the rotating
model); the other reference's rows are reported for information.

With noisy sensors (``hardware``) each case flies ``K`` seeds of the same noise on both
plants and the counted checks follow :mod:`spaceslew.studies.validate_noise`'s criterion;
a case that settles on neither plant (the hardware flown may keep a law from settling)
reports its settle-time row as such, and passes it: the plants agree. A case whose target
needs more angular momentum than the flown wheel holds (:mod:`spaceslew.studies.validate_wheel`:
physically unreachable as stated, on any plant and under any law) is compared up to the
wheel's saturation and reports the named outcome with both numbers; its counted row
beside the comparisons is the plants' agreement on when the wheel saturates.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from spaceslew.io.table import format_table
from spaceslew.params import DEFAULT_SPACECRAFT, IDEAL_HARDWARE, Hardware, SpacecraftParams
from spaceslew.params.hardware import describe_hardware
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import (
    FIG3_SETTINGS,
    FIG4_SETTINGS,
    FIG6_DURATION_S,
    Scenario,
    fig6_tracking,
    rest_to_rest,
)
from spaceslew.studies.validate_noise import (
    NOISE_SEEDS,
    SPREAD_FRACTION,
    energy_bound_ratio,
    is_noisy,
    seeded_hardware,
)
from spaceslew.studies.validate_wheel import WheelLimit, saturation_index, until, wheel_limit

#: J, energies below this are not compared (relative errors of nothing).
ENERGY_FLOOR_J = 1e-9
#: The flexible modes whose frequencies are compared.
N_FREQUENCIES_COMPARED = 3


@dataclass(frozen=True)
class Thresholds:
    """Pass limits of the cross-validation (at the default segment count).

    Attributes:
        frequency_rel: relative error of the first three flexible frequencies.
        hub_angle_deg: deg, largest |theta_mujoco - theta_modal| over the run.
        energy_rel: relative elastic-energy difference where above ENERGY_FLOOR_J.
        settle_time_s: s, |settle_mujoco - settle_modal|.
    """

    frequency_rel: float = 5e-3
    hub_angle_deg: float = 0.01
    energy_rel: float = 0.05
    settle_time_s: float = 0.1


#: The reference whose checks count, and the one reported alongside for information.
REFERENCES = ("modal-rotating", "modal")


@dataclass(frozen=True)
class Check:
    case: str
    quantity: str
    value: float
    threshold: float
    unit: str
    reference: str = "-"
    counted: bool = True

    @property
    def passed(self) -> bool:
        return bool(self.value <= self.threshold)


@dataclass
class ValidationReport:
    """The checks, the frequency table, and the MuJoCo model they were made on
    (``n_segments``; ``calibration``: the springs' provenance the model carries), the
    hardware flown (its tables, and the file it came from if any) and the sensor seeds."""

    checks: list[Check] = field(default_factory=list)
    frequencies: dict[str, list[float]] = field(default_factory=dict)
    n_segments: int | None = None
    calibration: dict | None = None
    hardware: dict = field(default_factory=IDEAL_HARDWARE.to_dict)
    spacecraft_file: str | None = None
    seeds: list[int] = field(default_factory=lambda: [0])

    @property
    def passed(self) -> bool:
        return all(check.passed for check in self.checks if check.counted)

    def to_dict(self) -> dict:
        return {
            "passed": self.passed,
            "n_segments": self.n_segments,
            "calibration": self.calibration,
            "hardware": self.hardware,
            "spacecraft_file": self.spacecraft_file,
            "seeds": self.seeds,
            "frequencies": self.frequencies,
            "checks": [
                {
                    "case": c.case,
                    "quantity": c.quantity,
                    "reference": c.reference,
                    "value": c.value if math.isfinite(c.value) else None,
                    "threshold": c.threshold,
                    "unit": c.unit,
                    "passed": c.passed,
                    "counted": c.counted,
                }
                for c in self.checks
            ],
        }


def validation_cases(duration_s: float | None = None) -> dict[str, Scenario]:
    """The paper's three closed-loop cases, as scenarios on the default spacecraft."""
    return {
        "fig3": rest_to_rest(15.0, settings=dict(FIG3_SETTINGS), duration=duration_s),
        "fig4": rest_to_rest(15.0, settings=dict(FIG4_SETTINGS), duration=duration_s),
        "fig6": fig6_tracking(
            settings=dict(FIG3_SETTINGS), duration=duration_s or FIG6_DURATION_S
        ),
    }


def compare_runs(
    case: str,
    mujoco: SlewResult,
    reference: SlewResult,
    limits: Thresholds,
    counted: bool = True,
) -> list[Check]:
    """The hub-angle, energy and settle-time checks of one case against one reference."""
    angle_gap_deg = math.degrees(float(np.max(np.abs(mujoco.hub_angle - reference.hub_angle))))
    energy = reference.elastic_energy
    compared = energy > ENERGY_FLOOR_J
    energy_gap = (
        float(np.max(np.abs(mujoco.elastic_energy[compared] / energy[compared] - 1.0)))
        if compared.any()
        else 0.0
    )
    name = reference.metadata.get("plant", "-")
    rows = (
        ("max hub-angle difference", angle_gap_deg, limits.hub_angle_deg, "deg"),
        ("elastic-energy relative difference", energy_gap, limits.energy_rel, "-"),
        (*settle_row([mujoco], [reference]), limits.settle_time_s, "s"),
    )
    return [Check(case, q, v, limit, unit, name, counted) for q, v, limit, unit in rows]


def settle_row(mujoco: list[SlewResult], reference: list[SlewResult]) -> tuple[str, float]:
    """(quantity, s): the worst seed's :func:`settle_time_gap`, named ``settles on neither
    plant`` (0 s: they agree) when no run of either plant settles."""
    settled = [r.metrics()["settle_time"] is not None for r in (*mujoco, *reference)]
    if not any(settled):
        return "settle-time difference (settles on neither plant)", 0.0
    gaps = [settle_time_gap(m, r) for m, r in zip(mujoco, reference, strict=True)]
    return "settle-time difference", max(gaps)


def settle_time_gap(first: SlewResult, second: SlewResult) -> float:
    """s, |settle_1 - settle_2|; inf when either run never settles (nothing to compare:
    a case must be long enough to settle on both plants)."""
    settle = [r.metrics()["settle_time"] for r in (first, second)]
    if settle[0] is None or settle[1] is None:
        return math.inf
    return abs(float(settle[0]) - float(settle[1]))


def compare_seeded(
    case: str, mujoco: list[SlewResult], reference: list[SlewResult], limits: Thresholds
) -> list[Check]:
    """The counted checks of one case over seeds of the same noise on both plants
    (:mod:`spaceslew.studies.validate_noise`): the worst seed's hub-angle and settle-time
    differences, and the energy's worst ratio to its bound (pass: <= 1)."""
    if len(mujoco) == 1:
        return compare_runs(case, mujoco[0], reference[0], limits)
    name = reference[0].metadata.get("plant", "-")
    angle_gap_deg = max(
        math.degrees(float(np.max(np.abs(m.hub_angle - r.hub_angle))))
        for m, r in zip(mujoco, reference, strict=True)
    )
    ratio = energy_bound_ratio(mujoco, reference, limits.energy_rel, ENERGY_FLOOR_J)
    energy = (
        f"elastic-energy difference / max({limits.energy_rel:g} E, "
        f"{SPREAD_FRACTION:g} sigma over {len(mujoco)} seeds)"
    )
    rows = (
        (
            f"max hub-angle difference ({len(mujoco)} seeds)",
            angle_gap_deg,
            limits.hub_angle_deg,
            "deg",
        ),
        (energy, ratio, 1.0, "-"),
        (*settle_row(mujoco, reference), limits.settle_time_s, "s"),
    )
    return [Check(case, q, v, limit, unit, name) for q, v, limit, unit in rows]


def compare_saturated(
    case: str,
    mujoco: list[SlewResult],
    reference: list[SlewResult],
    limits: Thresholds,
    wheel: WheelLimit,
    max_wheel_speed: float,
) -> list[Check] | None:
    """The checks of a case beyond its wheel's capacity (``wheel``), or None if some run's
    wheel never reaches ``max_wheel_speed`` (rad/s; then the case is compared whole): the
    comparisons of :func:`compare_seeded` up to the first saturation of any run, the
    plants' saturation times against ``settle_time_s`` (counted, as the settle time is
    for a case that settles), and the whole run's hub-angle gap (information)."""
    plants = (mujoco, reference)
    first = [[saturation_index(r, max_wheel_speed) for r in plant] for plant in plants]
    if any(k is None for plant in first for k in plant):
        return None
    last = min(k for plant in first for k in plant)  # type: ignore[type-var]
    times = [
        [float(r.t[k]) for r, k in zip(p, ks, strict=True)]
        for p, ks in zip(plants, first, strict=True)
    ]
    window = f" (until the wheel saturates, t <= {float(mujoco[0].t[last]):.4g} s)"
    upto = [[until(r, last) for r in plant] for plant in plants]
    checks = [
        dataclasses.replace(c, quantity=c.quantity + window)
        for c in compare_seeded(case, *upto, limits)
        if not c.quantity.startswith("settle-time")
    ]
    gap = max(abs(m - r) for m, r in zip(*times, strict=True))
    name = reference[0].metadata.get("plant", "-")
    at = ", ".join(f"{t:.4g}" for t in times[0])
    outcome = f"{wheel.describe()}; wheel at its limit at t = {at} s on MuJoCo: plants' difference"
    whole = max(
        math.degrees(float(np.max(np.abs(m.hub_angle - r.hub_angle))))
        for m, r in zip(mujoco, reference, strict=True)
    )
    return [
        *checks,
        Check(case, outcome, gap, limits.settle_time_s, "s", name),
        Check(case, "max hub-angle difference, whole run (the target runs away)", whole,
              limits.hub_angle_deg, "deg", name, counted=False),
    ]  # fmt: skip


def frequency_checks(
    params: SpacecraftParams, n_segments: int, limits: Thresholds, calibration: str | None = None
) -> tuple[list[Check], dict[str, list[float]]]:
    from spaceslew.models.mjcf import DEFAULT_CALIBRATION, mujoco_frequencies_hz
    from spaceslew.reference.modal import build_modal_model

    n_modes = N_FREQUENCIES_COMPARED + 1
    modal_hz = build_modal_model(params, n_modes=n_modes).frequencies_hz
    springs = calibration or DEFAULT_CALIBRATION
    mujoco_hz = mujoco_frequencies_hz(params, n_segments, n_modes, calibration=springs)
    checks = [
        Check(
            "modes",
            f"flexible mode {i} frequency rel. error",
            abs(mujoco_hz[i] / modal_hz[i] - 1.0),
            limits.frequency_rel,
            "-",
        )
        for i in range(1, n_modes)
    ]
    table = {"modal_hz": [float(f) for f in modal_hz], "mujoco_hz": [float(f) for f in mujoco_hz]}
    return checks, table


def validate(
    params: SpacecraftParams = DEFAULT_SPACECRAFT,
    n_segments: int | None = None,
    cases: dict[str, Scenario] | None = None,
    limits: Thresholds = Thresholds(),
    progress: Callable[[str], None] | None = None,
    references: tuple[str, ...] = REFERENCES,
    calibration: str | None = None,
    force: bool = False,
    hardware: Hardware = IDEAL_HARDWARE,
    seeds: int | None = None,
    spacecraft_file: str | None = None,
) -> ValidationReport:
    """Run every case on MuJoCo and on each reference; the first reference counts.

    Every run flies ``hardware`` (:mod:`spaceslew.params.hardware`; default: the paper's
    ideal hardware; ``spacecraft_file``: the file it came from, for the report). Noisy
    sensors fly ``seeds`` seeds (default :data:`NOISE_SEEDS`) on MuJoCo and the counted
    reference, the other reference the first seed (module docstring).

    ``n_segments`` and ``calibration`` (the MuJoCo springs,
    :data:`spaceslew.models.mjcf.CALIBRATIONS`) default to the model's defaults. Every
    MuJoCo run's cost is checked before any model is built (``force``: no wall-time
    limit; :func:`spaceslew.sim.simulate.check_before_build`).
    """
    from spaceslew.models.mjcf import DEFAULT_CALIBRATION, DEFAULT_N_SEGMENTS, spring_calibration
    from spaceslew.sim.simulate import check_before_build, run

    n_segments = n_segments or DEFAULT_N_SEGMENTS
    springs = calibration or DEFAULT_CALIBRATION
    bases = {
        name: scenario.with_(
            spacecraft=params,
            n_segments=n_segments,
            calibration=springs,
            force=force,
            hardware=hardware,
        )  # fmt: skip
        for name, scenario in (cases or validation_cases()).items()
    }
    durations = {
        name: check_before_build(base.with_(plant="mujoco"))[0] for name, base in bases.items()
    }
    checks, table = frequency_checks(params, n_segments, limits, springs)
    provenance = spring_calibration(params, n_segments, springs).provenance()
    flown = seeded_hardware(hardware, (seeds or NOISE_SEEDS) if is_noisy(hardware) else 1)
    report = ValidationReport(
        checks, table, n_segments, provenance, hardware.to_dict(), spacecraft_file,
        [h.sensors.seed for h in flown],
    )  # fmt: skip
    for name, base in bases.items():
        if progress:
            progress(name)
        mujoco = [run(base.with_(plant="mujoco", hardware=h)) for h in flown]
        counted = [run(base.with_(plant=references[0], hardware=h)) for h in flown]
        wheel = wheel_limit(base, durations[name])
        saturated = wheel and compare_saturated(
            name, mujoco, counted, limits, wheel, hardware.actuator.max_wheel_speed
        )
        report.checks += saturated or compare_seeded(name, mujoco, counted, limits)
        for reference in references[1:]:
            result = run(base.with_(plant=reference))
            report.checks += compare_runs(name, mujoco[0], result, limits, counted=False)
    return report


def format_report(report: ValidationReport) -> str:
    """The model's segments and springs, the checks as a text table (value and limit with
    their unit), then PASSED/FAILED."""
    springs = report.calibration
    model = f"MuJoCo model: N = {report.n_segments} segments per appendage"
    if springs:
        model += f", springs {springs.get('method', '?')} ({springs.get('reason', '')})"
    head = ["case", "reference", "check", "value", "limit", "result"]
    unit = {c: "" if c.unit == "-" else f" {c.unit}" for c in report.checks}  # "-": a ratio
    rows = [
        [
            c.case,
            c.reference,
            c.quantity,
            f"{c.value:.4g}{unit[c]}",
            f"{c.threshold:.3g}{unit[c]}",
            ("PASS" if c.passed else "FAIL") if c.counted else "(info)",
        ]
        for c in report.checks
    ]
    table = format_table(head, rows, left=3)
    return f"{model}\n{hardware_line(report)}\n{table}\n" + (
        "PASSED" if report.passed else "FAILED"
    )


def hardware_line(report: ValidationReport) -> str:
    """``Hardware flown: ...`` (the file, the parts not ideal, the sensor seeds)."""
    source = f" ({report.spacecraft_file})" if report.spacecraft_file else ""
    seeds = report.seeds
    noise = f"; sensor seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else ""
    return f"Hardware flown{source}: {describe_hardware(report.hardware)}{noise}"
