"""The figures of a campaign: distributions, sensitivities, and the pass fraction.

Written by :func:`write_campaign_figures` from the ``runs.parquet`` table (never from a
re-run): histograms of the settle time and of the residual elastic energy per law, the
settle time against each dispersed parameter, and per law the fraction of runs that
settled (status ``ok`` and a settle time) with its 95 % Wilson score interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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


def _axes() -> tuple[Any, Any]:
    """A new figure (object API: no pyplot state) and its axes."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6, 4), layout="constrained")
    return figure, figure.subplots()


def _save(figure: Any, path: Path) -> None:
    for axes in figure.axes:
        if axes.get_legend_handles_labels()[0]:
            axes.legend()
    with staged_file(path) as staged:
        figure.savefig(staged, format="png", dpi=100)


def _histogram(runs: Any, column: str, label: str, path: Path) -> None:
    figure, axes = _axes()
    for law, rows in runs.groupby("law", sort=False):
        values = rows[column].dropna()
        if len(values):
            axes.hist(values, bins=30, alpha=0.6, label=f"{law} ({len(values)} settled)")
    axes.set_xlabel(label)
    axes.set_ylabel("runs")
    _save(figure, path)


def write_campaign_figures(runs: Any, parameters: Sequence[str], directory: Path) -> list[Path]:
    """Write the campaign's PNG figures into ``directory``; return their paths."""
    directory = Path(directory)
    paths = [directory / "settle_time_hist.png", directory / "residual_energy_hist.png"]
    _histogram(runs, "settle_time", "settle time (s)", paths[0])
    _histogram(runs, "residual_elastic_energy", "residual elastic energy (J)", paths[1])
    for parameter in parameters:
        figure, axes = _axes()
        for law, rows in runs.groupby("law", sort=False):
            axes.plot(rows[parameter], rows["settle_time"], ".", label=law, alpha=0.6)
        axes.set_xlabel(f"{parameter} (SI)")
        axes.set_ylabel("settle time (s)")
        paths.append(directory / f"settle_time_vs_{parameter}.png")
        _save(figure, paths[-1])
    figure, axes = _axes()
    for k, (_law, rows) in enumerate(runs.groupby("law", sort=False)):
        passed = int(((rows["status"] == "ok") & rows["settle_time"].notna()).sum())
        low, high = wilson_interval(passed, len(rows))
        fraction = passed / len(rows)
        bars = [[max(fraction - low, 0.0)], [max(high - fraction, 0.0)]]  # round-off
        axes.errorbar([k], [fraction], yerr=bars, fmt="o")
    axes.set_xticks(range(runs["law"].nunique()), list(runs["law"].unique()))
    axes.set_ylabel("fraction settled (95 % Wilson interval)")
    axes.set_ylim(0.0, 1.05)
    paths.append(directory / "pass_fraction.png")
    _save(figure, paths[-1])
    return paths
