"""Plots of the limits study (``spaceslew limits``), drawn from its JSON document.

:func:`plot_sensitivity`: each law's residual elastic energy on the modal plant, over the
rigid bang-bang's, against the flexible-frequency error; :func:`plot_pareto`: settle time
over t_rigid against robustness width. Both read the document of
:meth:`spaceslew.studies.limits.LimitsStudy.as_dict` and never simulate.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from spaceslew.control.registry import law_entry

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_pareto", "plot_sensitivity"]


def _is_open_loop(row: Mapping[str, Any]) -> bool:
    """Whether the row's law is an open-loop profile (its registry entry says)."""
    return not law_entry(str(row["registered_law"])).closed_loop


def plot_sensitivity(document: Mapping[str, Any]) -> Figure:
    """Residual energy / rigid bang-bang's against frequency error, open-loop laws left,
    closed-loop laws right; the 5 % threshold dashed."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5), sharey=True, layout="constrained")
    errors = document["frequency_errors_pct"]
    for row in document["rows"]:
        ax = axes[0] if _is_open_loop(row) else axes[1]
        ax.semilogy(errors, document["sensitivity"][row["law"]], marker=".", label=row["law"])
    for ax, title in zip(
        axes, ("open loop", "closed loop, hub-only except lqr-modal"), strict=True
    ):
        ax.axhline(document["threshold"], color="k", linestyle="--", linewidth=1)
        ax.set_xlabel("flexible-frequency error (%)")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.set_ylabel("residual elastic energy / rigid bang-bang's (ratio, log scale)")
    fig.suptitle(
        f"{document['angle_deg']:g} deg rest-to-rest, modal plant: residual energy against "
        f"frequency error (dashed: {document['threshold']:g}, the robustness-width threshold)"
    )
    return fig


def plot_pareto(document: Mapping[str, Any]) -> Figure:
    """Settle time / t_rigid (modal plant) against the robustness width (upper - lower)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 6), layout="constrained")
    for row in document["rows"]:
        ratio = row["modal"]["settle_time_ratio"]
        if ratio is None:
            continue
        lower, upper = row["width_pct"]
        marker = "s" if _is_open_loop(row) else "o"
        ax.scatter(upper - lower, ratio, marker=marker, s=50)
        ax.annotate(row["law"], (upper - lower, ratio), textcoords="offset points", xytext=(5, 4))
    ax.axhline(1.0, color="k", linestyle=":", linewidth=1)
    errors = document["frequency_errors_pct"]
    swept = max(errors) - min(errors)
    ax.axvline(swept, color="grey", linestyle="--", linewidth=1)
    ax.annotate(
        f"sweep limit: {min(errors):+g} to {max(errors):+g} %;\nlaws here span it (clipped)",
        (swept, 1.0), textcoords="offset points", xytext=(-6, 8), ha="right", fontsize=8,
        color="grey",
    )  # fmt: skip
    threshold = 100 * document["threshold"]
    ax.set_xlabel(
        f"robustness width: frequency-error band with residual energy < {threshold:g} % of "
        "the rigid bang-bang's (%)"
    )
    ax.set_ylabel("settle time / t_rigid on the modal plant (ratio; 1: the rigid minimum)")
    ax.set_title(
        f"{document['angle_deg']:g} deg rest-to-rest: time against robustness\n"
        "(squares open loop, circles closed loop; laws that never settle omitted)"
    )
    ax.grid(True, alpha=0.3)
    return fig
