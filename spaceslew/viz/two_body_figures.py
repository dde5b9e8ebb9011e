"""Fig 8 of the paper and its flexible-only companion (the R2P2 two-body system).

``fig8``: the 10 deg synchronised rest-to-rest slew of the R2P2 two-body system;
``fig8_flexible_only``: the same slew of body B alone with A's attitude held. Each is
drawn in two rows. The first is the paper's Fig 8, for body B: (a) the control of B,
``U_B`` (N*m), with its derived limit dotted and the rigid bang-bang of the same
equivalent inertia dashed; (b) B's elastic energy; (c) B's phase plane with the
switching line of the smooth law. The second shows what the two-body design keeps in
check: (d) the three commands divided by their derived limits (one profile in constant
ratios, plus the lateral damping of eq 57: the three curves coincide, so each is drawn
in its own style); (e) the angle the scenario keeps still (``phi`` synchronised, A's
attitude flexible-only), deg, which no loop acts on (the ratios alone keep it), with its
drift rate over the last quarter of the run in the title; (f) the joint offset ``Y``, mm.

:data:`FIGURES` holds both (catalogued by :mod:`spaceslew.viz.figures`). The figures'
``plant`` option maps ``"mujoco"`` to the
MuJoCo model and ``"modal"`` (the single-body reference plant) to R2P2's own reference,
the rigid two-body model.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from spaceslew.control.multibody import SCENARIOS
from spaceslew.r2p2.results import body_b_run
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import rigid_time, run
from spaceslew.sim.results import SlewResult
from spaceslew.viz import plots
from spaceslew.viz.figure_spec import (
    QUICK_CONTROL_DT,
    QUICK_DURATION_FACTOR,
    QUICK_DURATION_MARGIN_S,
    FigureOptions,
    FigureSpec,
    rigid_reference_of,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: figures' plant option -> R2P2 plant.
PLANT_OF_OPTION = {"mujoco": "mujoco", "modal": "rigid"}
_COMMANDS = ("U_A", "U_B", "F_y")
#: Line styles of panel (d): the three ratios coincide (one profile), so each is drawn
#: differently (wide and pale, dashed, dotted) to stay visible on top of the others.
_COMMAND_STYLES: dict[str, dict[str, Any]] = {
    "U_A": {"linewidth": 5.0, "alpha": 0.35},
    "U_B": {"linewidth": 2.0, "linestyle": "--"},
    "F_y": {"linewidth": 1.2, "linestyle": ":", "color": "black"},
}
#: Fraction of the run, at its end, over which the held angle's drift rate is fitted.
DRIFT_WINDOW = 0.25


def r2p2_scenario(options: FigureOptions, scenario: str) -> R2P2Scenario:
    """The 10 deg rest-to-rest of ``scenario`` on the options' plant (shortened if quick)."""
    base = R2P2Scenario(
        scenario=scenario, plant=PLANT_OF_OPTION[options.plant], n_segments=options.n_segments
    )
    if not options.quick:
        return base
    t_f = rigid_time(base)
    return base.with_(
        control_dt=QUICK_CONTROL_DT,
        duration=QUICK_DURATION_FACTOR * t_f + QUICK_DURATION_MARGIN_S,
    )


def _reference(result: SlewResult) -> Any:
    """The exact rigid bang-bang of B's U_B channel (equivalent inertia, U_B's limit)."""
    return rigid_reference_of(result).trace(float(result.t[-1]))


def _draw_commands(ax: Axes, result: SlewResult) -> None:
    limits = result.metadata["limits"]
    for name in _COMMANDS:
        ratio = result.series[name] / abs(float(limits[name]))
        ax.plot(result.t, ratio, label=f"{name} / its limit", **_COMMAND_STYLES[name])
    for sign in (1.0, -1.0):
        ax.axhline(sign, color="0.45", linestyle=":", linewidth=1.0)
    ax.set_ylim(-1.25, 1.25)
    _finish(
        ax,
        "command / derived limit (dimensionless)",
        "(d) the three actuators: one profile, the ratios coincide",
    )


def held_angle(result: SlewResult) -> tuple[np.ndarray, str]:
    """rad, the angle the scenario keeps still (phi synchronised, A's attitude change
    flexible-only), and its name."""
    if result.metadata["scenario"] == SCENARIOS[0]:
        return result.series["phi"], "φ"
    return result.series["theta_a"] - result.series["theta_a"][0], "θ_A"


def drift_rate(t: np.ndarray, angle: np.ndarray, window: float = DRIFT_WINDOW) -> float:
    """rad/s, the least-squares slope of ``angle`` over the last ``window`` of the run."""
    tail = t >= t[-1] - window * (t[-1] - t[0])
    return float(np.polyfit(t[tail], angle[tail], 1)[0])


def _draw_held_angle(ax: Axes, result: SlewResult) -> None:
    values, name = held_angle(result)
    label = "φ, angle between the bodies" if name == "φ" else "θ_A, A's attitude change"
    ax.plot(result.t, np.degrees(values), label=label, color="tab:purple")
    rate_deg_s = np.degrees(drift_rate(result.t, values))
    _finish(ax, "angle (deg)", f"(e) {name}: ratios alone, no loop; drift {rate_deg_s:.1e} deg/s")


def _draw_offset(ax: Axes, result: SlewResult) -> None:
    ax.plot(result.t, 1e3 * result.series["lateral_y"], label="Y", color="tab:brown")
    _finish(ax, "joint offset Y (mm)", "(f) lateral offset at the joint")


def _finish(ax: Axes, ylabel: str, title: str) -> None:
    ax.set_xlabel(plots.TIME_LABEL)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")


def plot_r2p2(result: SlewResult, title: str) -> Figure:
    """The two rows of the module docstring for one two-body result."""
    from matplotlib.figure import Figure

    b = body_b_run(result)
    label = f"body B ({result.metadata['plant']})"
    reference = _reference(result)
    fig = Figure(figsize=(15.0, 8.4), layout="constrained")
    (ax_u, ax_energy, ax_phase), (ax_cmd, ax_held, ax_y) = fig.subplots(2, 3)
    plots.draw_control(ax_u, b, [f"U_B, {label}"], reference)
    plots.draw_elastic_energy(ax_energy, b, [label])
    switching = plots.result_switching_function(b)
    plots.draw_phase_plane(
        ax_phase, b, [label], reference, switching, *plots.switching_label_of(b)
    )
    for ax, head in zip((ax_u, ax_energy, ax_phase), ("(a) B:", "(b) B:", "(c) B:"), strict=True):
        ax.set_title(f"{head} {ax.get_title()}")
    _draw_commands(ax_cmd, result)
    _draw_held_angle(ax_held, result)
    _draw_offset(ax_y, result)
    fig.suptitle(title)
    return fig


def _title(result: SlewResult) -> str:
    meta, s = result.metadata, result.series
    settings = meta["controller_settings"]
    angle = float(np.degrees(meta["target"]["angle"]))
    held, name = held_angle(result)
    return (
        f"R2P2 {meta['scenario']}: {angle:g} deg rest-to-rest of body B on {meta['plant']}, "
        f"T1 = {settings['smooth_T1']:g} s, α = {settings['smooth_alpha']:g}, "
        f"β = {settings['smooth_beta']:g} (tanh in {settings['smooth_tanh_unit']}); "
        f"max |{name}| = {np.degrees(np.max(np.abs(held))):.3g} deg, "
        f"max |Y| = {1e3 * np.max(np.abs(s['lateral_y'])):.3g} mm"
    )


def _draw(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    main = next(iter(results.values()))
    return plot_r2p2(main, _title(main))


def _runs_of(scenario: str) -> Any:
    def runs(options: FigureOptions) -> dict[str, Any]:
        return {f"{scenario} ({options.plant})": r2p2_scenario(options, scenario)}

    return runs


#: The two figures, in the order they are made.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "fig8",
        "R2P2 10 deg synchronised rest-to-rest (Fig 8): control of body B (rigid bang-bang "
        "dashed), B's elastic energy, B's phase plane; the three actuators over their "
        "derived limits, φ and Y",
        _runs_of(SCENARIOS[0]),
        _draw,
        runner=run,  # type: ignore[arg-type]  # an R2P2Scenario, not a Scenario
    ),
    FigureSpec(
        "fig8_flexible_only",
        "R2P2 10 deg rest-to-rest of body B alone, A's attitude held (eqs 55-56): control "
        "of B, elastic energy, phase plane; the three actuators, θ_A and Y",
        _runs_of(SCENARIOS[1]),
        _draw,
        runner=run,  # type: ignore[arg-type]
    ),
)
