"""The figures of a campaign: distributions, sensitivities, and the pass fraction.

Written by :func:`write_campaign_figures` from the ``runs.parquet`` table (never from a
re-run): histograms of the settle time and of the residual elastic energy per law, each
law's settle-time CDF (unsettled runs as never), the settle time against each dispersed
parameter, and per law the fraction of runs that settled (status ``ok`` and a settle
time) with its 95 % Wilson score interval. Settle times are in t_rigid (each run's
rigid-body minimum time, eq 10), with the project's goal line; every title names the
laws and what the caller adds (plant, slew, samples).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from spaceslew.io.atomic import staged_file

__all__ = ["wilson_interval", "write_campaign_figures"]

#: z of the two-sided 95 % normal quantile.
Z_95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (Wilson 1927), in [0, 1]."""
    if trials <= 0:
        return 0.0, 1.0
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


#: The project's goal on the settle time, in t_rigid (as
#: :data:`spaceslew.studies.compare.GOAL_SETTLE_RATIO`; viz sits below studies).
GOAL_SETTLE_RATIO = 1.3


def _axes(title: str) -> tuple[Any, Any]:
    """A new figure (object API: no pyplot state) and its axes, titled."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7, 4.5), layout="constrained")
    axes = figure.subplots()
    axes.set_title(title, fontsize=9)
    return figure, axes


def _save(figure: Any, path: Path) -> None:
    for axes in figure.axes:
        if axes.get_legend_handles_labels()[0]:
            axes.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    with staged_file(path) as staged:
        figure.savefig(staged, format="png", dpi=100)


def _settled(rows: Any) -> Any:
    return (rows["status"] == "ok") & rows["settle_time"].notna()


def _settle_ratio(rows: Any) -> Any:
    """settle time / t_rigid of each run (NaN: not settled)."""
    return (rows["settle_time"] / rows["t_rigid"]).where(_settled(rows))


def _goal_line(axes: Any, vertical: bool) -> None:
    line = axes.axvline if vertical else axes.axhline
    line(GOAL_SETTLE_RATIO, color="k", linestyle="--", linewidth=1, label="goal 1.3 t_rigid")


def _settle_histogram(runs: Any, title: str, path: Path) -> None:
    figure, axes = _axes(title)
    for law, rows in runs.groupby("law", sort=False):
        values = _settle_ratio(rows).dropna()
        if len(values):
            axes.hist(
                values, bins=30, alpha=0.6, label=f"{law} ({len(values)}/{len(rows)} settled)"
            )
    _goal_line(axes, vertical=True)
    axes.set_xlabel("settle time / t_rigid (1; t_rigid the rigid-body minimum time, eq 10)")
    axes.set_ylabel("runs")
    _save(figure, path)


def _settle_cdf(runs: Any, title: str, path: Path) -> None:
    """Each law's empirical CDF of settle time / t_rigid over all its runs: a run that
    never settled counts as infinitely slow, so the curve ends at the settled fraction."""
    import numpy as np

    figure, axes = _axes(title)
    for law, rows in runs.groupby("law", sort=False):
        values = np.sort(_settle_ratio(rows).dropna().to_numpy())
        if len(values):
            fraction = np.arange(1, len(values) + 1) / len(rows)
            axes.step(values, fraction, where="post", label=f"{law} ({len(rows)} runs)")
    _goal_line(axes, vertical=True)
    axes.set_xlabel("settle time / t_rigid (1; t_rigid the rigid-body minimum time, eq 10)")
    axes.set_ylabel("fraction of runs settled by then (1)")
    axes.set_ylim(0.0, 1.02)
    _save(figure, path)


def _energy_histogram(runs: Any, title: str, path: Path) -> None:
    import numpy as np
    from matplotlib.ticker import LogFormatterSciNotation, LogLocator

    figure, axes = _axes(title)
    values = runs["residual_elastic_energy"].where(_settled(runs)).dropna()
    positive = values[values > 0]
    if len(positive):
        low, high = np.log10(positive.min()), np.log10(positive.max())
        bins = np.logspace(low - 0.05, high + 0.05, 31)
        for law, rows in runs.groupby("law", sort=False):
            energy = rows["residual_elastic_energy"].where(_settled(rows)).dropna()
            if len(energy[energy > 0]):
                axes.hist(energy[energy > 0], bins=bins, alpha=0.6, label=law)
        axes.set_xscale("log")
        axes.xaxis.set_major_locator(LogLocator(numticks=6))
        axes.xaxis.set_major_formatter(LogFormatterSciNotation())
    axes.set_xlabel("residual elastic energy at the settle time (J, log scale; settled runs)")
    axes.set_ylabel("runs")
    _save(figure, path)


def _sensitivity(runs: Any, parameter: str, unit: str, title: str, path: Path) -> None:
    figure, axes = _axes(title)
    for law, rows in runs.groupby("law", sort=False):
        axes.plot(rows[parameter], _settle_ratio(rows), ".", label=law, alpha=0.6)
    _goal_line(axes, vertical=False)
    axes.set_xlabel(f"{parameter} ({unit})")
    axes.set_ylabel("settle time / t_rigid (1)")
    _save(figure, path)


def _pass_fraction(runs: Any, title: str, path: Path) -> None:
    figure, axes = _axes(title)
    laws = list(runs["law"].unique())
    for k, (_law, rows) in enumerate(runs.groupby("law", sort=False)):
        passed = int(_settled(rows).sum())
        low, high = wilson_interval(passed, len(rows))
        fraction = passed / len(rows)
        axes.bar([k], [high - low], bottom=[low], width=0.5, alpha=0.3, color=f"C{k}")
        axes.plot([k - 0.25, k + 0.25], [fraction, fraction], color=f"C{k}", linewidth=2)
        axes.annotate(
            f"{passed}/{len(rows)}\n[{low:.3f}, {high:.3f}]",
            (k, low), textcoords="offset points", xytext=(0, -4), ha="center", va="top",
            fontsize=8,
        )  # fmt: skip
    axes.set_xticks(range(len(laws)), laws, rotation=20, ha="right", fontsize=8)
    axes.set_xlim(-0.6, len(laws) - 0.4)
    axes.set_ylabel("fraction of runs settled (1); bar: 95 % Wilson interval")
    axes.set_ylim(0.0, 1.05)
    _save(figure, path)


def write_campaign_figures(
    runs: Any,
    parameters: Sequence[str],
    directory: Path,
    title: str = "",
    units: Mapping[str, str] | None = None,
) -> list[Path]:
    """Write the campaign's PNG figures into ``directory``; return their paths.

    ``title``: what every figure's title adds after the laws (the plant, the slew, the
    samples); ``units``: each dispersed parameter's SI unit (its axis label)."""
    directory = Path(directory)
    heading = ", ".join(map(str, runs["law"].unique())) + (f"\n{title}" if title else "")
    paths = [directory / f"{name}.png" for name in ("settle_time_hist", "settle_time_cdf",
             "residual_energy_hist")]  # fmt: skip
    _settle_histogram(runs, heading, paths[0])
    _settle_cdf(runs, heading, paths[1])
    _energy_histogram(runs, heading, paths[2])
    for parameter in parameters:
        paths.append(directory / f"settle_time_vs_{parameter}.png")
        unit = (units or {}).get(parameter, "SI")
        _sensitivity(runs, parameter, unit, heading, paths[-1])
    paths.append(directory / "pass_fraction.png")
    _pass_fraction(runs, heading, paths[-1])
    return paths
