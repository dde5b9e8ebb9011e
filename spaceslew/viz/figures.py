"""The figures from one call: an explicit catalogue of figure builders.

:func:`make_figures` runs every figure of :data:`CATALOGUE` on the default spacecraft
(or a given one) and writes, into one directory::

    fig2.png ... fig8.png       one PNG per figure
    fig3/result.npz, summary.json, replay.rrd
                                the figure's main run (save_result + write_replay)
    fig4/<overlay>/...          extra runs drawn on a figure (e.g. the LQR of Fig 4)
    report.md                   the metrics of every run, one table

A figure is a :class:`~spaceslew.viz.figure_spec.FigureSpec`. The catalogue lists the
paper's Figs 2-6 (:mod:`spaceslew.viz.paper_figures`) and the two-body Fig 8 with its
flexible-only companion (:mod:`spaceslew.viz.two_body_figures`); adding a figure is one
entry in its module's ``FIGURES``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.io.progress import progress_bar
from spaceslew.io.table import format_table
from spaceslew.params import SpacecraftParams
from spaceslew.sim.results import SETTLE_RULE, SlewResult, format_metric, save_result
from spaceslew.sim.scenario import Scenario
from spaceslew.viz import paper_figures, two_body_figures
from spaceslew.viz.figure_spec import FigureOptions, FigureSpec, Overlay, Runner
from spaceslew.viz.replay import REPLAY_FILE, write_replay

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from tqdm import tqdm

__all__ = [
    "CATALOGUE",
    "FigureCatalogue",
    "FigureOptions",
    "FigureSpec",
    "FiguresReport",
    "figure_names",
    "figure_spec",
    "make_figures",
    "planned_runs",
]


@dataclass(frozen=True)
class FigureCatalogue:
    """Figures by name (made in this order) and the extra runs drawn on them."""

    figures: Mapping[str, FigureSpec]
    overlays: Mapping[str, Sequence[Overlay]] = field(default_factory=dict)

    @classmethod
    def of(
        cls, specs: Sequence[FigureSpec], overlays: Mapping[str, Sequence[Overlay]] | None = None
    ) -> FigureCatalogue:
        """A catalogue of ``specs`` (names must be unique) and ``overlays``."""
        figures = {spec.name: spec for spec in specs}
        if len(figures) != len(specs):
            raise ParameterError(f"figure names repeat: {[spec.name for spec in specs]}")
        return cls(figures, dict(overlays or {}))

    def names(self) -> list[str]:
        """Names of the figures, in the order they are made."""
        return list(self.figures)

    def spec(self, name: str) -> FigureSpec:
        """The figure ``name``."""
        if name not in self.figures:
            raise ParameterError(f"unknown figure {name!r}; available: {self.names()}")
        return self.figures[name]

    def planned_runs(self, spec: FigureSpec, options: FigureOptions) -> dict[str, Scenario]:
        """The figure's own runs, then its overlays (label -> scenario)."""
        runs = dict(spec.runs(options))
        for label, scenario in self.overlays.get(spec.name, ()):
            if label in runs:
                raise ParameterError(f"figure {spec.name!r} already has a run labelled {label!r}")
            runs[label] = scenario(options)
        return runs


#: Every figure spaceslew makes.
CATALOGUE = FigureCatalogue.of(
    [*paper_figures.FIGURES, *two_body_figures.FIGURES], paper_figures.OVERLAYS
)


def figure_names() -> list[str]:
    """Names of the catalogued figures, in the order they are made."""
    return CATALOGUE.names()


def figure_spec(name: str) -> FigureSpec:
    """The catalogued figure ``name``."""
    return CATALOGUE.spec(name)


def planned_runs(spec: FigureSpec, options: FigureOptions) -> dict[str, Scenario]:
    """A catalogued figure's own runs, then its overlays (label -> scenario)."""
    return CATALOGUE.planned_runs(spec, options)


#: PNG resolution, dots per inch (the figures are 10-15 in wide: ~1500 px).
PNG_DPI = 100


REPORT_FILE = "report.md"


@dataclass
class RunRecord:
    """One finished run: its figure, label, directory and metrics."""

    figure: str
    label: str
    directory: Path
    result: SlewResult


@dataclass
class FiguresReport:
    """What :func:`make_figures` wrote."""

    out_dir: Path
    pngs: list[Path] = field(default_factory=list)
    runs: list[RunRecord] = field(default_factory=list)
    report: Path | None = None


def slug(label: str) -> str:
    """A directory name for a run label: lower case, [a-z0-9-] only."""
    text = "".join(c if c.isalnum() else "-" for c in label.lower())
    return "-".join(part for part in text.split("-") if part) or "run"


#: Runs many ``(runner, scenario)`` jobs, e.g. over processes; returns their results in
#: order (``spaceslew.studies.figures.run_in_parallel``).
RunMany = Callable[[Sequence[tuple[Runner, Any]], bool], list[SlewResult]]


def make_figures(
    out_dir: str | Path,
    options: FigureOptions | None = None,
    names: Sequence[str] | None = None,
    progress: bool = True,
    catalogue: FigureCatalogue | None = None,
    run_many: RunMany | None = None,
) -> FiguresReport:
    """Make the figures ``names`` of ``catalogue`` (default: every figure of
    :data:`CATALOGUE`) into ``out_dir``.

    Each figure's runs are simulated (every run of every figure first, through
    ``run_many``, when given), saved (``save_result``) and, with ``options.replays``,
    replayed to ``replay.rrd``; then the figure is drawn and saved as ``<name>.png``.
    ``report.md`` tabulates the metrics of every run.
    """
    options = options or FigureOptions()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    catalogue = catalogue or CATALOGUE
    specs = [catalogue.spec(name) for name in (names or catalogue.names())]
    plans = [(spec, catalogue.planned_runs(spec, options)) for spec in specs]
    from spaceslew.sim.study_cost import check_study_cost

    every = [s for _, runs in plans for s in runs.values() if isinstance(s, Scenario)]
    check_study_cost(every, 1, "figures", force=options.force)
    report = FiguresReport(out)
    done: list[SlewResult] = []
    if run_many is not None:
        jobs = [
            (spec.runner or _default_runner(), s) for spec, runs in plans for s in runs.values()
        ]
        done = run_many(jobs, progress)
    finished = iter(done)
    total = sum(len(runs) + 1 for _, runs in plans)
    with progress_bar(total, "figures", progress, unit="step", leave=True) as bar:
        for spec, runs in plans:
            known = [next(finished) for _ in runs] if done else None
            results = _run_figure(spec, runs, options, out, report, bar, progress, known)
            bar.set_postfix_str(f"{spec.name}: drawing")
            report.pngs.append(_save_png(spec.draw(results, options), out / f"{spec.name}.png"))
            bar.update()
    report.report = write_report(report, options, catalogue)
    return report


def _run_figure(
    spec: FigureSpec,
    runs: Mapping[str, Scenario],
    options: FigureOptions,
    out: Path,
    report: FiguresReport,
    bar: tqdm,
    progress: bool,
    known: Sequence[SlewResult] | None = None,
) -> dict[str, SlewResult]:
    runner = spec.runner or _default_runner()
    results: dict[str, SlewResult] = {}
    for index, (label, scenario) in enumerate(runs.items()):
        bar.set_postfix_str(f"{spec.name}: {'saving' if known else 'running'} {label}")
        result = known[index] if known else runner(scenario, progress=progress)
        directory = out / spec.name if index == 0 else out / spec.name / slug(label)
        save_result(result, directory)
        if options.replays:
            write_replay(result, directory / REPLAY_FILE)
        results[label] = result
        report.runs.append(RunRecord(spec.name, label, directory, result))
        bar.update()
    return results


def _default_runner() -> Runner:
    from spaceslew.sim.simulate import run

    return run


def _save_png(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` atomically."""
    with staged_file(path) as temporary:
        fig.savefig(temporary, dpi=PNG_DPI, format="png")
    return path


_REPORT_COLUMNS = (
    ("t_rigid", "t_rigid (s)", "{:.3f}"),
    ("settle_time", "settle time (s)", "{:.3f}"),
    ("residual_elastic_energy", "residual energy (J)", "{:.3g}"),
    ("max_elastic_energy", "max energy (J)", "{:.3g}"),
    ("final_elastic_energy", "final energy (J)", "{:.3g}"),
    ("peak_torque", "peak torque (N·m)", "{:.3f}"),
    ("final_error_deg", "final error (deg)", "{:.2e}"),
    ("torque_sign_changes", "sign changes", "{:d}"),
)


def report_table(runs: Sequence[RunRecord]) -> str:
    """The metrics of every run as a markdown table."""
    head = ["figure", "run", "plant", "law", *(title for _, title, _ in _REPORT_COLUMNS)]
    rows = []
    for record in runs:
        metrics = record.result.metrics()
        meta = record.result.metadata
        cells = [record.figure, record.label, str(meta.get("plant")), str(meta.get("law"))]
        cells += [format_metric(metrics[key], fmt) for key, _, fmt in _REPORT_COLUMNS]
        rows.append(cells)
    return format_table(head, rows, markdown=True)


def spacecraft_table(params: SpacecraftParams) -> str:
    """The spacecraft's parameters as a markdown table (value and SI unit)."""
    rows = [[f"`{key}`", f"{value:g}", unit] for key, value, unit in params.unit_rows()]
    return format_table(["parameter", "value", "unit"], rows, markdown=True)


def write_report(
    report: FiguresReport, options: FigureOptions, catalogue: FigureCatalogue | None = None
) -> Path:
    """``report.md``: the options, each figure's caption and file, the metrics table."""
    lines = [
        "# spaceslew figures",
        "",
        f"Plant: {options.plant}"
        + (" (quick: shorter runs, coarser control period; a smoke test)" if options.quick else "")
        + ". The spacecraft of the single-body figures (Figs 2-6; Fig 8 is the two-body "
        "system of `spaceslew.params.R2P2Params`):",
        "",
        spacecraft_table(options.spacecraft),
        "",
        "## Figures",
        "",
    ]
    for png in report.pngs:
        spec = (catalogue or CATALOGUE).spec(png.stem)
        lines.append(f"- `{png.name}`: {spec.caption}")
    lines += ["", "## Metrics of every run", "", report_table(report.runs), ""]
    lines.append(
        f"Settle time: first time after which {SETTLE_RULE} (`never` if they do not); "
        "residual energy: the elastic energy at that time."
    )
    path = report.out_dir / REPORT_FILE
    with staged_file(path) as temporary:
        temporary.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
