"""A campaign's verdict per law: the table ``spaceslew campaign`` ends with.

From ``runs.parquet`` (never a re-run), one row per law:

* ``runs``, and the fraction that settled (status ``ok`` and a settle time) with its 95 %
  Wilson score interval (:func:`~spaceslew.viz.campaign_figures.wilson_interval`);
* the median, 90th and 99th percentile of settle time / t_rigid (each run's own t_rigid,
  eq 10, on its own spacecraft), a run that never settled counting as infinitely slow
  ("never"): the percentiles are order statistics of every run (numpy's
  ``inverted_cdf``, a run's own value, no interpolation);
* the median residual elastic energy over the reference energy ``E_bb``, bang-bang's
  residual energy on the nominal spacecraft with the ideal hardware, same plant and slew
  (one extra run, :func:`reference_energy`);
* the fraction of runs that meet the project's goal
  (:data:`~spaceslew.studies.compare.GOAL_SETTLE_RATIO` and
  :data:`~spaceslew.studies.compare.GOAL_ENERGY_RATIO`, as ``spaceslew compare``), with its
  Wilson interval.

"Good" is a settled fraction whose interval's lower end is near 1 and a p99 settle ratio
that is still a number: a law that leaves 1 % of the runs unsettled shows "never" there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from spaceslew.io.table import format_table
from spaceslew.params import Hardware, SpacecraftParams
from spaceslew.studies.campaign_spec import INITIAL_STATE, CampaignSpec
from spaceslew.studies.compare import GOAL_ENERGY_RATIO, GOAL_SETTLE_RATIO
from spaceslew.viz.campaign_figures import wilson_interval

__all__ = [
    "LawSummary",
    "campaign_table",
    "figure_context",
    "format_campaign_table",
    "parameter_unit",
    "reference_energy",
    "summarise_campaign",
]

#: The settle-ratio percentiles of the table.
PERCENTILES = (50.0, 90.0, 99.0)


@dataclass(frozen=True)
class LawSummary:
    """One law's row (module docstring). Ratios are dimensionless; ``math.inf``: never."""

    law: str
    runs: int
    settled: int
    settle_ratio_percentiles: tuple[float, ...]
    median_energy_ratio: float | None
    goal_passed: int | None

    @property
    def settled_interval(self) -> tuple[float, float]:
        return wilson_interval(self.settled, self.runs)

    @property
    def goal_interval(self) -> tuple[float, float] | None:
        return None if self.goal_passed is None else wilson_interval(self.goal_passed, self.runs)

    def as_dict(self) -> dict[str, Any]:
        finite = [p if math.isfinite(p) else None for p in self.settle_ratio_percentiles]
        return {
            "law": self.law,
            "runs": self.runs,
            "settled": self.settled,
            "settled_fraction_95": list(self.settled_interval),
            "settle_ratio_percentiles": dict(zip(map(str, PERCENTILES), finite, strict=True)),
            "median_energy_ratio": self.median_energy_ratio,
            "goal_passed": self.goal_passed,
            "goal_fraction_95": None if self.goal_interval is None else list(self.goal_interval),
        }


def _law_summary(law: str, rows: Any, reference: float | None) -> LawSummary:
    settled = ((rows["status"] == "ok") & rows["settle_time"].notna()).to_numpy()
    ratio = np.where(settled, rows["settle_time"] / rows["t_rigid"], np.inf)
    percentiles = tuple(float(np.percentile(ratio, p, method="inverted_cdf")) for p in PERCENTILES)
    if reference is None or reference <= 0.0:
        return LawSummary(law, len(rows), int(settled.sum()), percentiles, None, None)
    energy = np.where(settled, rows["residual_elastic_energy"] / reference, np.inf)
    median_energy = float(np.percentile(energy, 50.0, method="inverted_cdf"))
    goal = (ratio <= GOAL_SETTLE_RATIO) & (energy <= GOAL_ENERGY_RATIO)
    median = median_energy if math.isfinite(median_energy) else None
    return LawSummary(law, len(rows), int(settled.sum()), percentiles, median, int(goal.sum()))


def summarise_campaign(runs: Any, reference: float | None) -> list[LawSummary]:
    """One :class:`LawSummary` per law of ``runs`` (the runs.parquet table), in its order;
    ``reference``: E_bb in J (``None``: no energy ratio, no goal)."""
    return [_law_summary(law, rows, reference) for law, rows in runs.groupby("law", sort=False)]


def _ratio(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "never"


def _fraction(passed: int | None, runs: int, interval: tuple[float, float] | None) -> str:
    if passed is None or interval is None:
        return "n/a"
    return f"{passed / runs:.3f} [{interval[0]:.3f}, {interval[1]:.3f}]"


def format_campaign_table(summaries: Sequence[LawSummary], reference: float | None) -> str:
    """The text table, with the footnotes that say what each column is."""
    header = (
        "law", "runs", "settled [95 % CI]", "settle/t_rigid p50", "p90", "p99",
        "E/E_bb p50", "goal [95 % CI]",
    )  # fmt: skip
    rows = [
        (
            s.law, str(s.runs), _fraction(s.settled, s.runs, s.settled_interval),
            *(_ratio(p) for p in s.settle_ratio_percentiles),
            "n/a" if s.median_energy_ratio is None else f"{s.median_energy_ratio:.2e}",
            _fraction(s.goal_passed, s.runs, s.goal_interval),
        )
        for s in summaries
    ]  # fmt: skip
    energy = "bang-bang did not settle" if reference is None else f"{reference:.3e} J"
    notes = (
        f"E_bb = {energy}: bang-bang's residual elastic energy on the nominal spacecraft, "
        "ideal hardware. "
        f"Goal: settle <= {GOAL_SETTLE_RATIO} t_rigid with E <= {GOAL_ENERGY_RATIO:g} E_bb. "
        "never: the percentile falls on a run that did not settle."
    )
    return format_table(header, rows) + "\n" + notes


def reference_energy(spec: CampaignSpec, duration: float) -> float | None:
    """J, bang-bang's residual elastic energy on the nominal spacecraft with the ideal
    hardware (the campaign's plant, slew and ``duration`` s): the vibration a rigid
    minimum-time slew leaves in the structure. Flown with noisy sensors, bang-bang chatters
    to the end of the run and leaves no reference. ``None`` if it does not settle."""
    from spaceslew.params import IDEAL_HARDWARE
    from spaceslew.sim.simulate import run

    nominal = spec.nominal_scenario("bang-bang", duration).with_(hardware=IDEAL_HARDWARE)
    energy = run(nominal).metrics()["residual_elastic_energy"]
    return None if energy is None else float(energy)


def campaign_table(spec: CampaignSpec, runs: Any, duration: float) -> tuple[str, list[LawSummary]]:
    """The table of ``spec``'s finished campaign, from its ``runs`` (the runs.parquet
    table) of ``duration`` s each, and its rows."""
    reference = reference_energy(spec, duration)
    summaries = summarise_campaign(runs, reference)
    return format_campaign_table(summaries, reference), summaries


# --- what the figures say about themselves ---------------------------------------------


def parameter_unit(parameter: str) -> str:
    """The SI unit of a dispersible parameter (``"1"``: dimensionless)."""
    if parameter in INITIAL_STATE:
        return INITIAL_STATE[parameter]
    table, _, key = parameter.rpartition(".")
    units: Mapping[str, str] = (
        type(getattr(Hardware(), table)).UNITS if table else SpacecraftParams.UNITS
    )
    return units.get(key, "") or "1"


def figure_context(spec: CampaignSpec) -> dict[str, Any]:
    """``title`` (plant, slew, samples) and ``units`` (each dispersed parameter's) of the
    campaign's figures (:func:`spaceslew.viz.campaign_figures.write_campaign_figures`)."""
    angle_deg = abs(math.degrees(spec.initial["initial_error"]))
    title = f"{spec.plant} plant, {angle_deg:g}° slew, {spec.samples} samples per law"
    return {"title": title, "units": {p: parameter_unit(p) for p in spec.parameters}}
