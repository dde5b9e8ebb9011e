"""What a reader sees: matplotlib plots and the paper's figures, rerun replays (one
recording writer; the system picks its scene). Everything here reads results; nothing
re-runs a simulation except the figure catalogue's planned runs.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "plot_overview": "spaceslew.viz.plots",
    "plot_sensitivity": "spaceslew.viz.limits_plots",
    "plot_pareto": "spaceslew.viz.limits_plots",
    "plot_control": "spaceslew.viz.plots",
    "plot_phase_plane": "spaceslew.viz.plots",
    "write_replay": "spaceslew.viz.replay",
    "CATALOGUE": "spaceslew.viz.figures",
    "FigureOptions": "spaceslew.viz.figures",
    "make_figures": "spaceslew.viz.figures",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
