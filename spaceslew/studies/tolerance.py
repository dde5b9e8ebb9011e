"""How much sensor noise and delay each law tolerates before it stops settling.

Every closed-loop law of :data:`DEFAULT_ENTRIES`, designed on the nominal spacecraft, is
flown with the sensors of :data:`REFERENCE_SENSORS` scaled in two sweeps:

- **noise**: the attitude noise, the gyro's angle random walk and its bias instability
  all multiplied by each factor of ``noise_scales`` (no delay), ``seeds`` noise
  realisations per point;
- **delay**: the reference sample period with ``delay_samples`` of each value of
  ``delays`` and no noise (the delay alone).

Each run reports its settle time (the true hub state, :data:`~spaceslew.sim.results.
SETTLE_RULE`) and its pointing jitter: the RMS of the true attitude error and of its rate
over the last :data:`JITTER_WINDOW_S` of the run, which lasts ``duration_factor`` t_rigid
plus :data:`TAIL_S` so that a law that settles has settled well before the window. A
law's tolerance is the largest swept value at and below which every run settled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from spaceslew.control.registry import law_entry
from spaceslew.errors import NotAtRestError, ParameterError
from spaceslew.params import SensorParams
from spaceslew.sim.scenario import Scenario
from spaceslew.sim.sensors import sample_period
from spaceslew.sim.simulate import rigid_time
from spaceslew.studies.compare import Entry, default_entries
from spaceslew.studies.defaults import (
    TOLERANCE_DELAYS,
    TOLERANCE_NOISE_SCALES,
    TOLERANCE_SEEDS,
)
from spaceslew.studies.parallel import run_parallel, simulate

__all__ = [
    "DEFAULT_DELAYS",
    "DEFAULT_ENTRIES",
    "DEFAULT_NOISE_SCALES",
    "REFERENCE_SENSORS",
    "ToleranceStudy",
    "format_table",
    "tolerance",
]

#: The reference sensors, scaled by the noise sweep: a star tracker of 5 arcsec (1 sigma,
#: 2.4e-5 rad; small-satellite trackers quote 2-10 arcsec cross-boresight) and a
#: tactical-grade gyro of 0.15 deg/h^0.5 angle random walk (4.4e-5 rad/s^0.5) and 1 deg/h
#: bias instability (4.8e-6 rad/s), both sampled at 100 Hz (0.01 s).
REFERENCE_SENSORS = SensorParams(
    sample_period=0.01,
    attitude_noise=2.4e-5,
    gyro_angle_random_walk=4.4e-5,
    gyro_bias_instability=4.8e-6,
    gyro_bias_correlation_time=100.0,
)
DEFAULT_NOISE_SCALES = TOLERANCE_NOISE_SCALES
DEFAULT_DELAYS = TOLERANCE_DELAYS
DEFAULT_SEEDS = TOLERANCE_SEEDS
#: The closed-loop laws flown (the open-loop ones see no sensor; the registry says which
#: are).
TOLERANCE_LABELS = (
    "smooth-fig3", "smooth-fig4", "smooth-tuned", "tracked-time-optimal",
    "adaptive-time-optimal",
)  # fmt: skip
DEFAULT_ENTRIES = tuple(
    entry
    for entry in default_entries()
    if law_entry(entry.law).closed_loop and entry.label in TOLERANCE_LABELS
)
#: s, the window of the pointing jitter, at the end of the run.
JITTER_WINDOW_S = 5.0
#: Run length: DURATION_FACTOR t_rigid + TAIL_S.
DURATION_FACTOR = 3.0
TAIL_S = 10.0


@dataclass(frozen=True)
class Point:
    """One run of the study: a law, a sweep, the swept value, a seed."""

    label: str
    sweep: str  # "noise" | "delay"
    value: float  # the noise factor, or the delay in samples
    seed: int


def sensors_at(point: Point, reference: SensorParams) -> SensorParams:
    """The sensors of ``point``: the reference's noise scaled, or its delay set."""
    if point.sweep == "delay":
        quiet = replace(
            reference, attitude_noise=0.0, gyro_angle_random_walk=0.0, gyro_bias_instability=0.0
        )
        return replace(quiet, delay_samples=int(point.value))
    k = point.value
    return replace(
        reference,
        attitude_noise=k * reference.attitude_noise,
        gyro_angle_random_walk=k * reference.gyro_angle_random_walk,
        gyro_bias_instability=k * reference.gyro_bias_instability,
        seed=point.seed,
    )


def jitter_metrics(scenario: Scenario) -> dict[str, Any]:
    """One run's settle time (s, None if never) and its jitter (deg, deg/s RMS of the
    true error and rate over the last :data:`JITTER_WINDOW_S`). A law that refuses to
    start on what its sensors show (a rest-to-rest law seeing a rate beyond
    :data:`~spaceslew.control.base.REST_RATE_TOL`) never settles: ``refused`` says why."""
    try:
        result = simulate(scenario)
    except NotAtRestError as refusal:
        return {"settle_time": None, "jitter_deg": None, "rate_jitter_deg_s": None,
                "refused": str(refusal)}  # fmt: skip
    t = result.series["t"]
    window = t >= t[-1] - JITTER_WINDOW_S
    rms = {
        name: float(np.degrees(np.sqrt(np.mean(result.series[name][window] ** 2))))
        for name in ("error", "error_rate")
    }
    return {
        "settle_time": result.metrics()["settle_time"],
        "jitter_deg": rms["error"],
        "rate_jitter_deg_s": rms["error_rate"],
        "refused": None,
    }


@dataclass
class ToleranceStudy:
    """The runs of :func:`tolerance` and what they say of each law."""

    points: list[Point]
    runs: list[dict[str, Any]]
    labels: list[str]
    t_rigid: float
    reference: SensorParams
    settings: dict[str, Any] = field(default_factory=dict)

    def rows(self, label: str, sweep: str) -> list[dict[str, Any]]:
        """Per swept value of ``label``'s ``sweep``: the worst settle time (None if a
        run never settled) and the largest jitter over the seeds."""
        values = sorted({p.value for p in self.points if p.sweep == sweep})
        out = []
        for value in values:
            runs = [
                run
                for p, run in zip(self.points, self.runs, strict=True)
                if (p.label, p.sweep, p.value) == (label, sweep, value)
            ]
            settles = [run["settle_time"] for run in runs]
            out.append(
                {
                    "value": value,
                    "settled": sum(s is not None for s in settles),
                    "runs": len(runs),
                    "settle_time": None if None in settles else max(settles),
                    "jitter_deg": _worst(run["jitter_deg"] for run in runs),
                    "rate_jitter_deg_s": _worst(run["rate_jitter_deg_s"] for run in runs),
                    "refused": sum(run["refused"] is not None for run in runs),
                    "refusals": sorted({run["refused"] for run in runs if run["refused"]}),
                }
            )
        return out

    def tolerated(self, label: str, sweep: str) -> float | None:
        """The largest swept value at and below which every run settled (None: not even
        the first)."""
        best = None
        for row in self.rows(label, sweep):
            if row["settled"] < row["runs"]:
                break
            best = row["value"]
        return best

    def as_dict(self) -> dict[str, Any]:
        return {
            "t_rigid": self.t_rigid,
            "reference_sensors": self.reference.to_dict(),
            "settings": self.settings,
            "jitter_window_s": JITTER_WINDOW_S,
            "laws": {
                label: {
                    sweep: {
                        "rows": self.rows(label, sweep),
                        "tolerated": self.tolerated(label, sweep),
                    }
                    for sweep in ("noise", "delay")
                }
                for label in self.labels
            },
        }


def _worst(values: Any) -> float | None:
    """The largest of the values that exist (None: none do)."""
    present = [v for v in values if v is not None]
    return max(present) if present else None


def _points(
    entries: Sequence[Entry], scales: Sequence[float], delays: Sequence[int], seeds: int
) -> list[Point]:
    points = []
    for entry in entries:
        points += [Point(entry.label, "noise", k, s) for k in scales for s in range(seeds)]
        points += [Point(entry.label, "delay", float(d), 0) for d in delays]
    return points


def _check_cost(
    base: Scenario, entries: Sequence[Entry], per_entry: int, duration: float,
    workers: int | None,
) -> None:  # fmt: skip
    """The study's estimated wall time from one run per entry, before its points are
    made (:func:`spaceslew.sim.study_cost.check_study_cost`)."""
    from spaceslew.sim.study_cost import check_study_cost
    from spaceslew.studies.parallel import default_workers

    sample = [base.with_(law=e.law, settings=dict(e.settings), duration=duration) for e in entries]
    processes = workers or default_workers(per_entry * len(entries))
    check_study_cost(sample, processes, "tolerance", weights=[per_entry] * len(entries))


def check_sweeps(scales: Sequence[float], delays: Sequence[int], seeds: int) -> None:
    """Refuse an empty, negative or non-finite sweep, or fewer than one seed."""
    if not scales or any(not (math.isfinite(k) and k >= 0.0) for k in scales):
        raise ParameterError(f"noise scales must be finite and >= 0, got {list(scales)}")
    if not delays or any(d < 0 for d in delays):
        raise ParameterError(f"delays must be >= 0 samples, got {list(delays)}")
    if seeds < 1:
        raise ParameterError(f"seeds must be >= 1, got {seeds}")


def tolerance(
    base: Scenario,
    entries: Sequence[Entry] = DEFAULT_ENTRIES,
    noise_scales: Sequence[float] = DEFAULT_NOISE_SCALES,
    delays: Sequence[int] = DEFAULT_DELAYS,
    seeds: int = DEFAULT_SEEDS,
    reference: SensorParams = REFERENCE_SENSORS,
    workers: int | None = None,
    progress: bool = True,
) -> ToleranceStudy:
    """Run both sweeps of every entry on ``base``'s plant (module docstring); ``base``'s
    own sensors are replaced, its structure and actuator kept."""
    check_sweeps(noise_scales, delays, seeds)
    sample_period(reference, base.control_dt)  # a whole multiple of the control period
    t_rigid = rigid_time(base)
    duration = DURATION_FACTOR * t_rigid + TAIL_S
    by_label = {entry.label: entry for entry in entries}
    _check_cost(base, entries, len(noise_scales) * seeds + len(delays), duration, workers)
    points = _points(entries, noise_scales, delays, seeds)
    scenarios = [
        base.with_(
            law=by_label[p.label].law,
            settings=dict(by_label[p.label].settings),
            duration=duration,
            hardware=replace(base.hardware, sensors=sensors_at(p, reference)),
        )
        for p in points
    ]
    runs = run_parallel(scenarios, jitter_metrics, workers, "tolerance", progress)
    return ToleranceStudy(
        points, runs, list(by_label), t_rigid, reference,
        {"plant": base.plant, "angle_deg": -math.degrees(base.initial_error),
         "duration_s": duration, "seeds": seeds},
    )  # fmt: skip


def format_table(study: ToleranceStudy) -> str:
    """Each law's tolerated noise factor and delay, and its jitter at the reference noise."""
    period_ms = 1e3 * (study.reference.sample_period or 0.0)
    head = (
        "law                    noise tolerated   delay tolerated   jitter at 1x (deg)   "
        "refused at start"
    )
    lines = [head, "-" * len(head)]
    for label in study.labels:
        noise, delay = study.tolerated(label, "noise"), study.tolerated(label, "delay")
        at_one = [r for r in study.rows(label, "noise") if r["value"] == 1.0]
        jitter = (
            "-"
            if not at_one or at_one[0]["jitter_deg"] is None
            else (f"{at_one[0]['jitter_deg']:.2e}")
        )
        noise_text = "none" if noise is None else f"{noise:g}x"
        delay_text = "none" if delay is None else f"{delay * period_ms:g} ms"
        refused = sum(r["refused"] for r in study.rows(label, "noise"))
        refused += sum(r["refused"] for r in study.rows(label, "delay"))
        lines.append(
            f"{label:<22} {noise_text:>15}   {delay_text:>15}   {jitter:>18}   {refused:>16}"
        )
    return "\n".join(lines)
