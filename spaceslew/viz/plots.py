"""Matplotlib figures of slew results: control history, elastic energy, phase plane.

Every function takes results (:class:`~spaceslew.sim.results.SlewResult`, or any *trace*:
an object with ``t``, ``torque``, ``error`` and ``error_rate`` arrays in SI units, such
as the exact rigid-body reference of :mod:`spaceslew.viz.figures`) and returns a
:class:`matplotlib.figure.Figure` built with the object API: nothing is shown, no
global pyplot state is touched, so it works under any backend (Agg included) and the
caller decides where the figure goes. Several results on one axis are overlays; a
``reference`` is drawn dashed and black, as the paper draws its rigid bang-bang.

Units at the edges (deg, deg/s, mm), SI inside, as everywhere in the package.
matplotlib is imported only by the functions that draw, so the data helpers
(:func:`phase_limits`, :func:`switching_curve`, :func:`result_switching_function`) are
cheap to use elsewhere (the rerun replay draws the same switching curve).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from spaceslew.errors import ParameterError

if TYPE_CHECKING:  # matplotlib is imported by the functions that draw (see module doc)
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: A switching function s(e, e_dot) in SI units (rad, rad/s -> rad); vectorised.
SwitchingFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]

TIME_LABEL = "time t (s)"
TORQUE_LABEL = "control torque u (N·m)"
ENERGY_LABEL = "elastic energy (J)"
ERROR_LABEL = "error e (deg)"
ERROR_RATE_LABEL = "error rate ė (deg/s)"
#: Energies at or below this (J) are not drawn on the log axis (a rigid start has 0 J).
ENERGY_FLOOR_J = 1e-14
#: Decades of elastic energy shown below the peak (the paper's claim is a reduction "by
#: several orders of magnitude"; 9 decades show it without the t = 0 transient's tail).
ENERGY_DECADES = 9
#: Rates (across the phase-plane window) at which the switching curve is evaluated.
SWITCHING_SAMPLES = 2001
#: Fractional margin around the trajectories in the phase plane.
PHASE_MARGIN = 0.12

_REFERENCE_STYLE: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.2}
_LIMIT_STYLE: dict[str, Any] = {"color": "0.45", "linestyle": ":", "linewidth": 1.0}
_SWITCHING_STYLE: dict[str, Any] = {"color": "tab:red", "linestyle": "-.", "linewidth": 1.0}


class Trace(Protocol):
    """What the plots read from a result: sampled arrays in SI units."""

    @property
    def t(self) -> np.ndarray: ...  # s
    @property
    def torque(self) -> np.ndarray: ...  # N*m
    @property
    def error(self) -> np.ndarray: ...  # rad
    @property
    def error_rate(self) -> np.ndarray: ...  # rad/s


# --- helpers -----------------------------------------------------------------------


def _as_list(results: Any) -> list[Any]:
    return list(results) if isinstance(results, (list, tuple)) else [results]


def _labels_for(results: list[Any], labels: Sequence[str] | None) -> list[str]:
    if labels is None:
        return [_default_label(r) for r in results]
    if len(labels) != len(results):
        raise ParameterError(f"got {len(labels)} labels for {len(results)} results")
    return list(labels)


def _default_label(result: Any) -> str:
    meta = getattr(result, "metadata", {}) or {}
    return f"{meta.get('law', 'run')} ({meta.get('plant', '?')})"


def _max_torque(results: list[Any]) -> float | None:
    limits = [r.metadata.get("max_torque") for r in results if hasattr(r, "metadata")]
    limits = [float(u) for u in limits if u is not None]
    return max(limits) if limits else None


def _new_figure(width: float = 6.4, height: float = 4.0) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _finish(ax: Axes, xlabel: str, ylabel: str, title: str | None) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")


# --- single axes ---------------------------------------------------------------------


def draw_control(
    ax: Axes, results: Any, labels: Sequence[str] | None = None, reference: Trace | None = None
) -> None:
    """Torque histories u(t) (N*m) on ``ax``, with the +/- u0 limits dotted."""
    runs = _as_list(results)
    for run, label in zip(runs, _labels_for(runs, labels), strict=True):
        ax.plot(run.t, run.torque, label=label, linewidth=1.2)
    if reference is not None:
        ax.plot(
            reference.t, reference.torque, label=_default_ref_label(reference), **_REFERENCE_STYLE
        )
    u0 = _max_torque(runs)
    if u0 is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign * u0, **_LIMIT_STYLE)
        ax.set_ylim(-1.25 * u0, 1.25 * u0)
    _finish(ax, TIME_LABEL, TORQUE_LABEL, "control torque")


def draw_elastic_energy(
    ax: Axes,
    results: Any,
    labels: Sequence[str] | None = None,
    level: tuple[float, str] | None = None,
) -> None:
    """Elastic energies (J) on a log axis spanning ENERGY_DECADES below the peak; values
    <= ENERGY_FLOOR_J (the rigid start) are left out. ``level = (J, label)`` draws a
    dotted horizontal line (e.g. the static bending under a tracking torque)."""
    runs = _as_list(results)
    if level is not None:
        ax.axhline(level[0], label=level[1], **_LIMIT_STYLE)
    peak = 0.0
    for run, label in zip(runs, _labels_for(runs, labels), strict=True):
        energy = np.where(run.elastic_energy > ENERGY_FLOOR_J, run.elastic_energy, np.nan)
        ax.plot(run.t, energy, label=label, linewidth=1.2)
        peak = max(peak, float(np.nanmax(energy, initial=0.0)))
    ax.set_yscale("log")
    if peak > 0.0:
        ax.set_ylim(max(ENERGY_FLOOR_J, peak * 10.0**-ENERGY_DECADES), 3.0 * peak)
    _finish(ax, TIME_LABEL, ENERGY_LABEL, "elastic energy")


def draw_phase_plane(
    ax: Axes,
    results: Any,
    labels: Sequence[str] | None = None,
    reference: Trace | None = None,
    switching: SwitchingFunction | None = None,
    switching_label: str = "switching curve s = 0",
    switching_note: str | None = None,
) -> None:
    """Trajectories e (deg) vs e_dot (deg/s), start marked, with the curve s(e, e_dot) = 0
    (``switching_note`` written beside its highest point, if given)."""
    runs = _as_list(results)
    traces = runs + ([reference] if reference is not None else [])
    for run, label in zip(runs, _labels_for(runs, labels), strict=True):
        line = ax.plot(np.degrees(run.error), np.degrees(run.error_rate), label=label)[0]
        ax.plot(
            np.degrees(run.error[0]), np.degrees(run.error_rate[0]), "o", color=line.get_color()
        )
    if reference is not None:
        ax.plot(
            np.degrees(reference.error),
            np.degrees(reference.error_rate),
            label=_default_ref_label(reference),
            **_REFERENCE_STYLE,
        )
    e_lim, rate_lim = phase_limits(traces)
    if switching is not None:
        curves = switching_curve(switching, e_lim, rate_lim)
        for k, curve in enumerate(curves):
            ax.plot(*curve.T, label=switching_label if k == 0 else None, **_SWITCHING_STYLE)
        if switching_note and curves:
            _note_highest_point(ax, np.concatenate(curves), switching_note)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.axvline(0.0, color="0.6", linewidth=0.6)
    ax.set_xlim(*e_lim)
    ax.set_ylim(*rate_lim)
    _finish(ax, ERROR_LABEL, ERROR_RATE_LABEL, "phase plane")


def _note_highest_point(ax: Axes, curve: np.ndarray, note: str) -> None:
    """``note`` to the right of the curve's steep part: beside it at 60 % of its largest
    |rate| (deg, deg/s), on a white box so it stays readable over the trajectories."""
    e, rate = curve[np.argmax(np.abs(curve[:, 1]))]
    ax.annotate(
        note,
        xy=(e, 0.6 * rate),
        xytext=(6, 0),
        textcoords="offset points",
        fontsize="x-small",
        color=_SWITCHING_STYLE["color"],
        va="center",
        bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "none", "pad": 1.5},
    )


def _default_ref_label(reference: Any) -> str:
    return str(getattr(reference, "label", "reference"))


def phase_limits(traces: Sequence[Trace]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits (deg, deg/s) holding every trace and the origin, with a margin."""
    e = np.degrees(np.concatenate([np.asarray(tr.error) for tr in traces] + [np.zeros(1)]))
    rate = np.degrees(np.concatenate([np.asarray(tr.error_rate) for tr in traces] + [np.zeros(1)]))
    return _padded(e), _padded(rate)


def _padded(values: np.ndarray) -> tuple[float, float]:
    low, high = float(np.min(values)), float(np.max(values))
    span = max(high - low, 1e-6)
    return low - PHASE_MARGIN * span, high + PHASE_MARGIN * span


def switching_curve(
    switching: SwitchingFunction,
    e_lim_deg: tuple[float, float],
    rate_lim_deg: tuple[float, float],
    n: int = SWITCHING_SAMPLES,
) -> list[np.ndarray]:
    """The curve ``s(e, e_dot) = 0`` inside the window, as polylines (deg, deg/s).

    Every switching function of the paper is ``s = e + f(e_dot)``: the parabola of
    eq (8)/(36) and the tanh line of eq (19)/(21). Its zero set is the graph
    ``e = -s(0, e_dot)``, evaluated at ``n`` rates across the window (the function is
    called, not re-derived); the parts outside the window are cut off.
    """
    rate_deg = np.linspace(*rate_lim_deg, n)
    e_deg = -np.degrees(np.asarray(switching(np.zeros(n), np.radians(rate_deg)), dtype=float))
    inside = (e_deg >= e_lim_deg[0]) & (e_deg <= e_lim_deg[1])
    runs = np.split(np.arange(n), np.flatnonzero(np.diff(inside.astype(int))) + 1)
    return [
        np.column_stack([e_deg[run], rate_deg[run]])
        for run in runs
        if inside[run[0]] and len(run) > 1
    ]


# --- figures -------------------------------------------------------------------------


def plot_control(
    results: Any, labels: Sequence[str] | None = None, reference: Trace | None = None
) -> Figure:
    """Torque history of one or more results (overlaid), reference dashed."""
    fig = _new_figure()
    draw_control(fig.add_subplot(), results, labels, reference)
    return fig


def plot_elastic_energy(results: Any, labels: Sequence[str] | None = None) -> Figure:
    """Elastic energy of one or more results on a log axis."""
    fig = _new_figure()
    draw_elastic_energy(fig.add_subplot(), results, labels)
    return fig


def plot_phase_plane(
    results: Any,
    labels: Sequence[str] | None = None,
    reference: Trace | None = None,
    switching: SwitchingFunction | None = None,
) -> Figure:
    """Phase plane (e, e_dot) in deg, deg/s, with the switching curve if given."""
    fig = _new_figure(5.2, 4.6)
    draw_phase_plane(fig.add_subplot(), results, labels, reference, switching)
    return fig


def plot_overview(
    results: Any,
    labels: Sequence[str] | None = None,
    reference: Trace | None = None,
    switching: SwitchingFunction | None = None,
    title: str | None = None,
    switching_label: tuple[str, str | None] = ("switching curve s = 0", None),
    energy_level: tuple[float, str] | None = None,
) -> Figure:
    """The paper's three panels: (a) control, (b) elastic energy (with ``energy_level``
    dotted, if given), (c) phase plane (the switching curve labelled and annotated by
    ``switching_label``, as :func:`switching_label_of` gives it)."""
    fig = _new_figure(15.0, 4.2)
    ax_u, ax_energy, ax_phase = fig.subplots(1, 3)
    draw_control(ax_u, results, labels, reference)
    draw_elastic_energy(ax_energy, results, labels, energy_level)
    draw_phase_plane(ax_phase, results, labels, reference, switching, *switching_label)
    for ax, letter in zip((ax_u, ax_energy, ax_phase), "abc", strict=True):
        ax.set_title(f"({letter}) {ax.get_title()}")
    if title:
        fig.suptitle(title)
    return fig


def plot_smoothing_functions(
    alphas: Sequence[float], T1: float | Sequence[float], s_max: float = 1.0
) -> Figure:
    """Fig 2: (a) ``tanh(s/(1-alpha))`` for several alpha against ``sgn(s)`` (eq 11);
    (b) the rise multiplier ``m(t) = tau^2 (3 - 2 tau)``, ``tau = min(t/T1, 1)`` (eq 12),
    for one or several rise times T1 (s).

    Both curves come from :mod:`spaceslew.control.smooth`, the functions the controller
    uses. ``s`` is in the unit it enters the tanh (rad by default, see ``tanh_unit``).
    """
    from spaceslew.control.smooth import rise_multiplier, tanh_sign

    fig = _new_figure(10.0, 4.0)
    ax_tanh, ax_m = fig.subplots(1, 2)
    s = np.linspace(-s_max, s_max, 801)
    ax_tanh.plot(s, np.sign(s), label="sgn(s)", **_REFERENCE_STYLE)
    for alpha in alphas:
        curve = np.vectorize(tanh_sign, otypes=[float])(s, alpha)
        ax_tanh.plot(s, curve, label=f"tanh(s/(1 − α)), α = {alpha:g}")
    _finish(ax_tanh, "switching function s (rad)", "smoothed sign (dimensionless)", None)
    ax_tanh.set_title("(a) tanh approximation of sgn(s), eq (11)")
    rise_times = [float(x) for x in np.atleast_1d(T1)]
    t = np.linspace(-0.1 * max(rise_times), 1.5 * max(rise_times), 601)
    for rise in rise_times:
        ax_m.plot(
            t, np.vectorize(rise_multiplier, otypes=[float])(t, rise), label=f"T1 = {rise:g} s"
        )
        ax_m.axvline(rise, **_LIMIT_STYLE)
    _finish(ax_m, TIME_LABEL, "multiplier m(t) (dimensionless)", None)
    ax_m.set_title("(b) rise multiplier m(t), eq (12)")
    return fig


def plot_intercept(accelerating: Any, symmetric: Any | None = None) -> Figure:
    """Fig 5: the exact rigid-body intercept of an accelerating target.

    ``accelerating`` (and the optional ``symmetric`` comparison, same start with a fixed
    target) are :class:`spaceslew.control.intercept.RigidIntercept`. (a) the phase plane: both
    saturated parabolas, the first one extended back to its equivalent rest angle
    ``e_hat0`` (eq 28), the switching curve ``s_p = 0`` (eq 36), the switch point
    (eq 43) against the symmetric switch ``e_hat0 / 2`` (eq 29); (b) the torque.
    """
    fig = _new_figure(12.0, 4.6)
    ax_phase, ax_u = fig.subplots(1, 2, width_ratios=[3, 2])
    curves = [(accelerating, {"color": "tab:blue"})]
    if symmetric is not None:
        curves.append((symmetric, {"color": "0.35", "linestyle": "--"}))
    traces = [
        _draw_intercept(ax_phase, ax_u, intercept, style, markers=k == 0)
        for k, (intercept, style) in enumerate(curves)
    ]
    e_lim, rate_lim = phase_limits(traces)
    lines = switching_curve(accelerating.switching_function, e_lim, rate_lim)
    for k, line in enumerate(lines):
        label = "switching curve s_p = 0, eq (36)" if k == 0 else None
        ax_phase.plot(*line.T, label=label, **_SWITCHING_STYLE)
    half = math_degrees(0.5 * accelerating.rest_angle)
    ax_phase.axvline(half, color="tab:blue", linestyle=":", label="ê0 / 2 (symmetric switch)")
    ax_phase.axhline(0.0, color="0.6", linewidth=0.6)
    ax_phase.axvline(0.0, color="0.6", linewidth=0.6)
    ax_phase.set_xlim(*e_lim)
    ax_phase.set_ylim(*rate_lim)
    _finish(ax_phase, ERROR_LABEL, ERROR_RATE_LABEL, "(a) phase plane, exact rigid body")
    ax_phase.legend(fontsize="small", loc="upper left")
    _finish(ax_u, TIME_LABEL, TORQUE_LABEL, "(b) control torque")
    u0 = accelerating.max_torque
    for sign in (1.0, -1.0):
        ax_u.axhline(sign * u0, **_LIMIT_STYLE)
    ax_u.set_ylim(-1.25 * u0, 1.25 * u0)
    return fig


#: The torque panel of Fig 5 runs this much past the later final time (shows the hold).
INTERCEPT_TIME_MARGIN = 1.15


def _draw_intercept(
    ax_phase: Axes, ax_u: Axes, intercept: Any, style: dict[str, Any], markers: bool
) -> Any:
    """One intercept: its two arcs, the first extended back to e_dot = 0 (dotted), its
    start (o), equivalent rest angle (^) and switch point (s); its torque."""
    t_f = intercept.times[1]
    trace = intercept.trace(INTERCEPT_TIME_MARGIN * t_f)
    ax_phase.plot(
        np.degrees(trace.error), np.degrees(trace.error_rate), label=intercept.label, **style
    )
    t_back = min(0.0, -intercept.inertia * intercept.e_dot0 / intercept.arc_torques[0])
    back = intercept.sample(np.linspace(t_back, 0.0, 200))
    ax_phase.plot(
        np.degrees(back["error"]),
        np.degrees(back["error_rate"]),
        linewidth=0.8,
        **{**style, "linestyle": ":"},
    )
    points = (
        ((intercept.e0, intercept.e_dot0), "o", "start"),
        ((intercept.rest_angle, 0.0), "^", "equivalent rest angle ê0, eq (28)"),
        (intercept.switch, "s", "switch point, eq (43)"),
    )
    for (e, rate), marker, label in points:
        ax_phase.plot(
            math_degrees(e),
            math_degrees(rate),
            marker,
            color=style["color"],
            label=label if markers else None,
        )
    ax_u.plot(trace.t, trace.torque, label=intercept.label, **style)
    return trace


def math_degrees(value: float) -> float:
    """deg from rad, for scalar markers."""
    return float(np.degrees(value))


#: How each law's switching curve is labelled in a phase plane, and the note written
#: beside its steepest point (None: no note).
SWITCHING_LABELS = {
    "bang-bang": ("switching parabola s = 0, eq (8)", None),
    "smooth": (
        "switching line s = 0, eq (21)",
        "vertical, e = −|e_switch| sgn(ė):\nthe tanh terms saturate for\n"
        "|ė| ≫ 1 − β (not a parabola)",
    ),
}


def switching_label_of(result: Any) -> tuple[str, str | None]:
    """The phase-plane label and note of a result's switching curve (:data:`SWITCHING_LABELS`)."""
    law = (getattr(result, "metadata", None) or {}).get("law")
    return SWITCHING_LABELS.get(str(law), ("switching curve s = 0", None))


def result_switching_function(result: Any) -> SwitchingFunction | None:
    """The switching function of a result's control law, rebuilt from its metadata.

    ``bang-bang``: the parabola of eq (8)/(36). ``smooth``: the line of eq (21) with the
    ``e_switch`` the controller planned from the run's initial state (the controller is
    rebuilt and planned, not run). Other laws: None (nothing to draw).
    """
    meta = getattr(result, "metadata", None) or {}
    law, settings = meta.get("law"), dict(meta.get("controller_settings") or {})
    if law not in ("bang-bang", "smooth"):
        return None
    inertia = float(settings.get("inertia", meta["total_inertia"]))
    u0 = float(settings.get("max_torque", meta["max_torque"]))
    acceleration = float((meta.get("target") or {}).get("acceleration", 0.0))
    if law == "bang-bang":
        from spaceslew.control.rigid import switching_function

        target = inertia * acceleration
        return _vectorised(lambda e, rate: switching_function(e, rate, inertia, u0, target))
    return _smooth_switching(result, settings, inertia, u0)


def _smooth_switching(
    result: Any, settings: dict[str, Any], inertia: float, u0: float
) -> SwitchingFunction:
    from spaceslew.control.base import Measurement, Target
    from spaceslew.control.smooth import TANH_UNITS, SmoothSlew, switching_line

    keys = ("T1", "alpha", "beta", "phi", "tanh_unit", "feedforward")
    controller = SmoothSlew(inertia, u0, **{k: settings[k] for k in keys if k in settings})
    stored = dict(result.metadata.get("target") or {})
    target = Target(**{k: float(stored.get(k, 0.0)) for k in ("angle", "rate", "acceleration")})
    start = Measurement(float(result.hub_angle[0]), float(result.hub_rate[0]))
    controller.plan(float(result.t[0]), start, target)
    k = TANH_UNITS[controller.tanh_unit]
    line, beta, phi = controller.line_angle, controller.beta, controller.phi
    return _vectorised(lambda e, rate: switching_line(k * e, k * rate, k * line, beta, phi))


def _vectorised(function: Callable[[float, float], float]) -> SwitchingFunction:
    return np.vectorize(function, otypes=[float])  # type: ignore[no-any-return]
