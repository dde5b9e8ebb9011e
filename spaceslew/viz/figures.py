"""The paper's figures from one call: a small registry of figure builders.

:func:`make_figures` runs every registered figure on the default spacecraft (or a
given one) and writes, into one directory::

    fig2.png ... fig6.png       one PNG per figure
    fig3/result.npz, summary.json, replay.rrd
                                the figure's main run (save_result + write_replay)
    fig4/<overlay>/...          extra runs added to a figure (e.g. the LQR of Fig 4)
    report.md                   the metrics of every run, one table

A figure is a :class:`FigureSpec`: a name, a caption, the runs it needs (``label ->
scenario``) and a ``draw`` function turning the finished results into a matplotlib
Figure. Other modules add figures with :func:`register_figure` (Fig 8, R2P2) and extra
runs to an existing figure with :func:`add_overlay` (the LQR of Fig 4), at import time;
listing the module in :data:`FIGURE_MODULES` is the only edit needed here.

The rigid-body references (the dashed bang-bang of Fig 3, the intercept of Fig 5) are
exact closed-form trajectories, :class:`RigidIntercept`, not simulations.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from spaceslew.control.rigid import arc_times
from spaceslew.control.tracking import (
    arc_torques,
    equivalent_rest_angle,
    parabolic_switching_function,
    switch_point,
    target_torque,
)
from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.io.progress import ProgressBar
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.sim.results import SETTLE_RULE, SlewResult, format_metric, save_result
from spaceslew.sim.scenario import (
    FIG3_SETTINGS,
    FIG4_SETTINGS,
    PLANTS,
    Scenario,
    fig6_tracking,
    rest_to_rest,
)
from spaceslew.viz import plots
from spaceslew.viz.replay import REPLAY_FILE, write_replay

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Rest-to-rest slew angle of Figs 3 and 4, deg (paper, captions).
FIG34_ANGLE_DEG = 15.0
#: alpha values drawn in Fig 2a and rise times in Fig 2b (those of Figs 3 and 4), s.
FIG2_ALPHAS = (0.0, 0.5, 0.8, 0.93, 0.97)
FIG2_RISE_TIMES_S = (FIG3_SETTINGS["T1"], FIG4_SETTINGS["T1"])
#: --quick: control period (s) and run length as a multiple of the rigid time plus a
#: margin (s). Enough to see the manoeuvre and the start of settling; for tests.
QUICK_CONTROL_DT = 2e-3
QUICK_DURATION_FACTOR = 1.6
QUICK_DURATION_MARGIN_S = 1.5
#: PNG resolution, dots per inch (the figures are 10-15 in wide: ~1500 px).
PNG_DPI = 100
REPORT_FILE = "report.md"


# --- exact rigid-body references ------------------------------------------------------


@dataclass(frozen=True)
class RigidIntercept:
    """The exact time-optimal rigid-body manoeuvre from ``(e0, e_dot0)`` to the origin.

    The rigid body ``I e_ddot = u - a`` (eq 26, ``a = I theta_ddot_target``) under the
    bang-bang law ``u = -u0 sgn(s)`` (eqs 7-8, 36) runs two saturated arcs, the first
    with torque ``u1`` on the error until the switch time ``t1``, the second with ``u2``
    until ``t_f`` (eqs 38-43; times from :func:`spaceslew.control.rigid.arc_times`), and
    then holds the origin with ``u = a``. With ``a = 0`` and ``e_dot0 = 0`` this is the
    rest-to-rest slew of eq (10): ``t1 = t_f / 2``.

    Attributes:
        e0: rad; e_dot0: rad/s; inertia: kg*m^2 (total, appendages rigid);
        max_torque: N*m, u0; target_acceleration: rad/s^2; label: legend text.
    """

    e0: float
    e_dot0: float
    inertia: float
    max_torque: float
    target_acceleration: float = 0.0
    label: str = "rigid bang-bang (exact)"

    @property
    def target_torque(self) -> float:
        """N*m, a = I theta_ddot_target (refused if |a| >= u0)."""
        return target_torque(self.inertia, self.target_acceleration, self.max_torque)

    @property
    def times(self) -> tuple[float, float]:
        """(t1, t_f), s: switch time and final time."""
        _, t1, t_f = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return t1, t_f

    @property
    def arc_torques(self) -> tuple[float, float]:
        """N*m, (u1, u2) of eq (39): the torque on the error on each arc."""
        sign, _, _ = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return arc_torques(sign, self.target_torque, self.max_torque)

    @property
    def rest_angle(self) -> float:
        """rad, e_hat0 of eq (28): where the first arc crosses e_dot = 0."""
        return equivalent_rest_angle(self.e0, self.e_dot0, self.arc_torques[0], self.inertia)

    @property
    def switch(self) -> tuple[float, float]:
        """(e_switch rad, e_dot_switch rad/s) of eqs (42)-(43)."""
        sign, _, _ = arc_times(
            self.e0, self.e_dot0, self.inertia, self.max_torque, self.target_torque
        )
        return switch_point(
            self.rest_angle, sign, self.target_torque, self.inertia, self.max_torque
        )

    def sample(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """The state at times ``t`` (s): ``error`` (rad), ``error_rate`` (rad/s),
        ``torque`` (N*m, on the body: ``u = I e_ddot + a``)."""
        t = np.asarray(t, dtype=float)
        (t1, t_f), (u1, u2) = self.times, self.arc_torques
        e_sw, rate_sw = self._state_after(t1, u1, self.e0, self.e_dot0)
        tau1, tau2 = np.minimum(t, t1), np.clip(t - t1, 0.0, t_f - t1)
        first = self._state_after(tau1, u1, self.e0, self.e_dot0)
        second = self._state_after(tau2, u2, e_sw, rate_sw)
        on_first = t < t1
        error = np.where(on_first, first[0], second[0])
        rate = np.where(on_first, first[1], second[1])
        net = np.where(on_first, u1, np.where(t < t_f, u2, 0.0))
        return {"error": error, "error_rate": rate, "torque": net + self.target_torque}

    def _state_after(
        self, tau: Any, u: float, e: float, e_dot: float
    ) -> tuple[np.ndarray, np.ndarray]:
        accel = u / self.inertia
        return e + e_dot * tau + 0.5 * accel * tau**2, e_dot + accel * tau

    def trace(self, t_end: float, n: int = 2001) -> Trace:
        """A plottable trace (t, error, error_rate, torque) on [0, t_end] s."""
        t_f = self.times[1]
        t = np.union1d(np.linspace(0.0, t_end, n), [self.times[0], t_f])
        t = t[t <= t_end]
        return Trace(t=t, label=self.label, **self.sample(t))

    def switching_function(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        """rad, s_p of eq (36) (vectorised), zero on the two arcs into the origin."""
        return np.vectorize(parabolic_switching_function, otypes=[float])(
            e, e_dot, self.target_torque, self.inertia, self.max_torque
        )


@dataclass(frozen=True)
class Trace:
    """A sampled curve with the fields the plots read (SI units)."""

    t: np.ndarray
    error: np.ndarray
    error_rate: np.ndarray
    torque: np.ndarray
    label: str = "reference"


def rigid_reference(scenario: Scenario) -> RigidIntercept:
    """The exact rigid bang-bang of a scenario's start, on its plant's total inertia."""
    return RigidIntercept(
        scenario.initial_error,
        scenario.initial_error_rate,
        scenario.spacecraft.total_inertia,
        scenario.spacecraft.max_torque,
        scenario.target_acceleration,
    )


# --- the registry ---------------------------------------------------------------------


@dataclass(frozen=True)
class FigureOptions:
    """How to make the figures.

    Attributes:
        plant: ``"mujoco"`` or ``"modal"``.
        quick: shorter runs at a coarser control period (:data:`QUICK_CONTROL_DT`).
        spacecraft: the spacecraft of every run.
        n_segments: MuJoCo segments per appendage (None: the model default).
        replays: also write ``replay.rrd`` beside every run.
    """

    plant: str = "mujoco"
    quick: bool = False
    spacecraft: SpacecraftParams = DEFAULT_SPACECRAFT
    n_segments: int | None = None
    replays: bool = True

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ParameterError(f"plant must be one of {list(PLANTS)}, got {self.plant!r}")

    def scenario(self, base: Scenario) -> Scenario:
        """``base`` on these options' plant and spacecraft (shortened if ``quick``)."""
        scenario = base.with_(
            plant=self.plant, spacecraft=self.spacecraft, n_segments=self.n_segments
        )
        if not self.quick:
            return scenario
        t_f = rigid_reference(scenario).times[1]
        return scenario.with_(
            control_dt=QUICK_CONTROL_DT,
            duration=QUICK_DURATION_FACTOR * t_f + QUICK_DURATION_MARGIN_S,
        )


#: What a figure's draw function receives: its runs' results by label (main run
#: first, then overlays in the order they were added), and the options.
Draw = Callable[[Mapping[str, SlewResult], FigureOptions], "Figure"]
Runs = Callable[[FigureOptions], Mapping[str, Scenario]]
Runner = Callable[[Scenario], SlewResult]


@dataclass(frozen=True)
class FigureSpec:
    """One figure: ``runs(options)`` (label -> scenario; may be empty for analytic
    figures), ``draw(results, options) -> Figure``, and how a scenario is run (by
    default :func:`spaceslew.sim.simulate.run`)."""

    name: str
    caption: str
    runs: Runs
    draw: Draw
    runner: Runner | None = None


@dataclass
class _Registry:
    figures: dict[str, FigureSpec] = field(default_factory=dict)
    overlays: dict[str, list[tuple[str, Callable[[FigureOptions], Scenario]]]] = field(
        default_factory=dict
    )


_REGISTRY = _Registry()
#: Modules imported before the registry is read, so that they can register their own
#: figures and overlays at import time (e.g. the R2P2 issue's Fig 8, the baselines'
#: LQR overlay on Fig 4): adding a figure is one entry here plus the module itself.
FIGURE_MODULES: tuple[str, ...] = ("spaceslew.studies.compare", "spaceslew.viz.two_body_figures")


def _load_figure_modules() -> None:
    for module in FIGURE_MODULES:
        importlib.import_module(module)


def register_figure(spec: FigureSpec) -> None:
    """Add (or replace) a figure; figures are made in the order they were registered."""
    _REGISTRY.figures[spec.name] = spec


def add_overlay(figure: str, label: str, scenario: Callable[[FigureOptions], Scenario]) -> None:
    """Add a run to ``figure``: ``scenario(options)`` is run, saved under
    ``DIR/<figure>/<label slug>/`` and drawn with the figure's other runs."""
    _REGISTRY.overlays.setdefault(figure, []).append((label, scenario))


def figure_names() -> list[str]:
    """Names of the registered figures, in the order they are made."""
    _load_figure_modules()
    return list(_REGISTRY.figures)


def figure_spec(name: str) -> FigureSpec:
    """The registered figure ``name``."""
    _load_figure_modules()
    if name not in _REGISTRY.figures:
        raise ParameterError(f"unknown figure {name!r}; available: {figure_names()}")
    return _REGISTRY.figures[name]


def planned_runs(spec: FigureSpec, options: FigureOptions) -> dict[str, Scenario]:
    """The figure's own runs, then its overlays (label -> scenario)."""
    _load_figure_modules()
    runs = dict(spec.runs(options))
    for label, scenario in _REGISTRY.overlays.get(spec.name, []):
        if label in runs:
            raise ParameterError(f"figure {spec.name!r} already has a run labelled {label!r}")
        runs[label] = scenario(options)
    return runs


# --- making the figures -----------------------------------------------------------------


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


def make_figures(
    out_dir: str | Path,
    options: FigureOptions | None = None,
    names: Sequence[str] | None = None,
    progress: bool = True,
) -> FiguresReport:
    """Make the figures ``names`` (default: all registered) into ``out_dir``.

    Each figure's runs are simulated, saved (``save_result``) and, with
    ``options.replays``, replayed to ``replay.rrd``; then the figure is drawn and saved
    as ``<name>.png``. ``report.md`` tabulates the metrics of every run.
    """
    options = options or FigureOptions()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = [figure_spec(name) for name in (names or figure_names())]
    plans = [(spec, planned_runs(spec, options)) for spec in specs]
    report = FiguresReport(out)
    total = sum(len(runs) + 1 for _, runs in plans)
    with ProgressBar(total, "figures", enabled=progress) as bar:
        for spec, runs in plans:
            results = _run_figure(spec, runs, options, out, report, bar)
            bar.show(f"{spec.name}: drawing")
            report.pngs.append(_save_png(spec.draw(results, options), out / f"{spec.name}.png"))
            bar.advance(f"{spec.name}.png written")
    report.report = write_report(report, options)
    return report


def _run_figure(
    spec: FigureSpec,
    runs: Mapping[str, Scenario],
    options: FigureOptions,
    out: Path,
    report: FiguresReport,
    bar: ProgressBar,
) -> dict[str, SlewResult]:
    runner = spec.runner or _default_runner()
    results: dict[str, SlewResult] = {}
    for index, (label, scenario) in enumerate(runs.items()):
        bar.show(f"{spec.name}: running {label}")
        result = runner(scenario)
        directory = out / spec.name if index == 0 else out / spec.name / slug(label)
        save_result(result, directory)
        if options.replays:
            write_replay(result, directory / REPLAY_FILE)
        results[label] = result
        report.runs.append(RunRecord(spec.name, label, directory, result))
        bar.advance(f"{spec.name}: {label} done")
    return results


def _default_runner() -> Runner:
    from spaceslew.sim.simulate import run

    return run


def _save_png(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` atomically."""
    with staged_file(path) as temporary:
        fig.savefig(temporary, dpi=PNG_DPI, format="png")
    return path


# --- report ----------------------------------------------------------------------------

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
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for record in runs:
        metrics = record.result.metrics()
        meta = record.result.metadata
        cells = [record.figure, record.label, str(meta.get("plant")), str(meta.get("law"))]
        cells += [format_metric(metrics[key], fmt) for key, _, fmt in _REPORT_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(report: FiguresReport, options: FigureOptions) -> Path:
    """``report.md``: the options, each figure's caption and file, the metrics table."""
    lines = [
        "# spaceslew figures",
        "",
        f"Plant: {options.plant}; quick: {options.quick}; spacecraft: "
        f"{options.spacecraft.to_dict()}.",
        "",
        "## Figures",
        "",
    ]
    for png in report.pngs:
        spec = figure_spec(png.stem)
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


# --- the paper's figures -------------------------------------------------------------------


def _no_runs(options: FigureOptions) -> dict[str, Scenario]:
    return {}


def _draw_fig2(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    return plots.plot_smoothing_functions(FIG2_ALPHAS, FIG2_RISE_TIMES_S)


def _fig3_runs(options: FigureOptions) -> dict[str, Scenario]:
    base = rest_to_rest(FIG34_ANGLE_DEG, settings=dict(FIG3_SETTINGS))
    return {"smooth (Fig 3 settings)": options.scenario(base)}


def _fig4_runs(options: FigureOptions) -> dict[str, Scenario]:
    base = rest_to_rest(FIG34_ANGLE_DEG, settings=dict(FIG4_SETTINGS))
    return {"smooth (Fig 4 settings)": options.scenario(base)}


def _fig6_runs(options: FigureOptions) -> dict[str, Scenario]:
    return {"smooth tracking": options.scenario(fig6_tracking())}


def _overview(results: Mapping[str, SlewResult], title: str, with_reference: bool) -> Figure:
    main = next(iter(results.values()))
    reference = None
    if with_reference:
        reference = _reference_of(main).trace(float(main.t[-1]))
    return plots.plot_overview(
        list(results.values()),
        list(results),
        reference=reference,
        switching=plots.result_switching_function(main),
        title=title,
    )


def _reference_of(result: SlewResult) -> RigidIntercept:
    """The exact rigid bang-bang from a result's start, its inertia and torque limit."""
    meta = result.metadata
    acceleration = float(meta.get("target", {}).get("acceleration", 0.0))
    label = "rigid bang-bang (exact)" if acceleration == 0.0 else "rigid intercept (exact)"
    return RigidIntercept(
        float(result.error[0]),
        float(result.error_rate[0]),
        float(meta["total_inertia"]),
        float(meta["max_torque"]),
        acceleration,
        label,
    )


def _draw_fig3(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    return _overview(results, f"Fig 3: {_fig34_title(FIG3_SETTINGS)}", with_reference=True)


def _draw_fig4(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    return _overview(results, f"Fig 4: {_fig34_title(FIG4_SETTINGS)}", with_reference=False)


def _fig34_title(settings: Mapping[str, float]) -> str:
    return (
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = {settings['T1']:g} s, "
        f"α = {settings['alpha']:g}, β = {settings['beta']:g}"
    )


def _draw_fig6(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    scenario = fig6_tracking()
    title = (
        f"Fig 6: accelerating target, e0 = {math.degrees(scenario.initial_error):.1f} deg, "
        f"ė0 = {math.degrees(scenario.initial_error_rate):g} deg/s, "
        f"target acceleration {math.degrees(scenario.target_acceleration):g} deg/s²"
    )
    return _overview(results, title, with_reference=True)


def _draw_fig5(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    accelerating = rigid_reference(options.scenario(fig6_tracking()))
    accelerating = replace(
        accelerating,
        label=f"target accelerating at {math.degrees(accelerating.target_acceleration):g} deg/s²",
    )
    symmetric = replace(accelerating, target_acceleration=0.0, label="same start, fixed target")
    return plots.plot_intercept(accelerating, symmetric)


register_figure(
    FigureSpec(
        "fig2",
        "smoothing functions: tanh(s/(1-α)) against sgn(s) for several α (eq 11), and the "
        "rise multiplier m(t) (eq 12) for the T1 of Figs 3 and 4",
        _no_runs,
        _draw_fig2,
    )
)
register_figure(
    FigureSpec(
        "fig3",
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = 0.35 s, α = 0.93, β = 0.97: control "
        "(rigid bang-bang of equal inertia dashed), elastic energy, phase plane",
        _fig3_runs,
        _draw_fig3,
    )
)
register_figure(
    FigureSpec(
        "fig4",
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = 1.0 s, α = β = 0.92 (relaxed "
        "smoothing); overlays (e.g. the LQR) drawn with it",
        _fig4_runs,
        _draw_fig4,
    )
)
register_figure(
    FigureSpec(
        "fig5",
        "rigid-body intercept of an accelerating target (Fig 6 start): the two saturated "
        "parabolas are not symmetric about the switch point",
        _no_runs,
        _draw_fig5,
    )
)
register_figure(
    FigureSpec(
        "fig6",
        "accelerating target intercept, e0 = -57.3 deg, ė0 = 2 deg/s, target acceleration "
        "5 deg/s²: control (exact rigid intercept dashed), elastic energy, phase plane",
        _fig6_runs,
        _draw_fig6,
    )
)
