"""Every figure ``spaceslew figures`` can make: the paper's (the catalogue of
:mod:`spaceslew.viz.figures`, made by default) and the study figures (the limits study's
sensitivity and Pareto figures, with ``--with-studies`` or ``--only``: :func:`default_names`).

The study figures have no runs of their own in the catalogue's sense: their draw function
runs the limits study (:func:`spaceslew.studies.limits.limits`, modal plant only, each
law's sweep one batch; coarser with ``quick``) once per options and draws from its
document. The paper figures' runs go over the cores (:func:`run_in_parallel`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import Scenario, rest_to_rest
from spaceslew.studies.limits import limits, sweep_errors
from spaceslew.studies.parallel import run_parallel
from spaceslew.viz import figures as viz_figures
from spaceslew.viz.figure_spec import QUICK_CONTROL_DT, FigureOptions, FigureSpec, Runner
from spaceslew.viz.limits_plots import plot_pareto, plot_sensitivity

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["CATALOGUE", "LIMITS_FIGURES", "default_names", "run_in_parallel"]

#: deg, the slew of the study figures (that of the paper's Figs 3 and 4).
LIMITS_ANGLE_DEG = 15.0
#: %, the frequency-error sweep of the figures: (max, step), and with ``quick``.
SWEEP_PCT = (30.0, 2.5)
QUICK_SWEEP_PCT = (30.0, 10.0)


@lru_cache(maxsize=4)
def limits_document(options: FigureOptions) -> dict[str, Any]:
    """The limits study for these options (modal plant), computed once per options."""
    base = rest_to_rest(LIMITS_ANGLE_DEG, spacecraft=options.spacecraft)
    sweep = SWEEP_PCT
    if options.quick:
        base, sweep = base.with_(control_dt=QUICK_CONTROL_DT), QUICK_SWEEP_PCT
    study = limits(base, errors_pct=sweep_errors(*sweep), plants=("modal",), progress=False)
    return study.as_dict()


def _no_runs(options: FigureOptions) -> dict[str, Scenario]:
    return {}


def _draw_sensitivity(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    return plot_sensitivity(limits_document(options))


def _draw_pareto(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    return plot_pareto(limits_document(options))


#: The limits study's figures.
LIMITS_FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "sensitivity",
        f"{LIMITS_ANGLE_DEG:g} deg rest-to-rest on the modal plant: every law's residual "
        "elastic energy over the rigid bang-bang's against the flexible-frequency error "
        "(-30 .. +30 %); `spaceslew limits`",
        _no_runs,
        _draw_sensitivity,
    ),
    FigureSpec(
        "pareto",
        f"{LIMITS_ANGLE_DEG:g} deg rest-to-rest on the modal plant: settle time / t_rigid "
        "against robustness width (band of frequency error below 5 % of bang-bang's "
        "residual energy); `spaceslew limits`",
        _no_runs,
        _draw_pareto,
    ),
)

#: Every figure of ``spaceslew figures``.
CATALOGUE = viz_figures.FigureCatalogue.of(
    [*viz_figures.CATALOGUE.figures.values(), *LIMITS_FIGURES],
    viz_figures.CATALOGUE.overlays,
)


def default_names(with_studies: bool = False) -> list[str]:
    """The figures ``spaceslew figures`` makes without ``--only``: the paper's, and with
    ``with_studies`` the study figures after them."""
    names = viz_figures.CATALOGUE.names()
    return names + [spec.name for spec in LIMITS_FIGURES] if with_studies else names


def _run_job(job: tuple[Runner, Any]) -> SlewResult:
    runner, scenario = job
    return runner(scenario, progress=False)


def run_in_parallel(jobs: Sequence[tuple[Runner, Any]], progress: bool) -> list[SlewResult]:
    """Every figure's runs over the cores, the longest first (the estimated wall time
    of each: :func:`spaceslew.sim.study_cost.scenario_wall_s`), results in order."""
    from spaceslew.sim.study_cost import scenario_wall_s

    def cost(index: int) -> float:
        scenario = jobs[index][1]
        return scenario_wall_s(scenario) if isinstance(scenario, Scenario) else 0.0

    order = sorted(range(len(jobs)), key=cost, reverse=True)
    found = run_parallel([jobs[i] for i in order], _run_job, None, "figures: runs", progress,
                         _job_note)  # fmt: skip
    results: list[Any] = [None] * len(jobs)
    for i, result in zip(order, found, strict=True):
        results[i] = result
    return results


def _job_note(job: tuple[Runner, Any]) -> str:
    return str(getattr(job[1], "law", ""))
