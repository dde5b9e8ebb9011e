"""The paper's figures 2-6 as :class:`~spaceslew.viz.figure_spec.FigureSpec` entries, and
the extra run drawn on Fig 4 (the terminal LQR).

The rigid-body references (the dashed bang-bang of Fig 3, the intercept of Fig 5) are
exact closed-form trajectories (:class:`~spaceslew.control.intercept.RigidIntercept`),
not simulations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import TYPE_CHECKING

from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import (
    FIG3_SETTINGS,
    FIG4_SETTINGS,
    Scenario,
    fig6_tracking,
    rest_to_rest,
)
from spaceslew.viz import plots
from spaceslew.viz.figure_spec import (
    FigureOptions,
    FigureSpec,
    Overlay,
    rigid_reference,
    rigid_reference_of,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIG34_ANGLE_DEG", "FIG4_LQR_LABEL", "FIGURES", "OVERLAYS"]

#: Label of the terminal LQR run drawn on Fig 4.
FIG4_LQR_LABEL = "terminal LQR (modal state)"

#: Rest-to-rest slew angle of Figs 3 and 4, deg (paper, captions).
FIG34_ANGLE_DEG = 15.0


#: alpha values drawn in Fig 2a and rise times in Fig 2b (those of Figs 3 and 4), s.
FIG2_ALPHAS = (0.0, 0.5, 0.8, 0.93, 0.97)


FIG2_RISE_TIMES_S = (FIG3_SETTINGS["T1"], FIG4_SETTINGS["T1"])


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


def _overview(
    results: Mapping[str, SlewResult],
    title: str,
    with_reference: bool,
    energy_level: tuple[float, str] | None = None,
) -> Figure:
    main = next(iter(results.values()))
    reference = None
    if with_reference:
        reference = rigid_reference_of(main).trace(float(main.t[-1]))
    return plots.plot_overview(
        list(results.values()),
        list(results),
        reference=reference,
        switching=plots.result_switching_function(main),
        title=title,
        switching_label=plots.switching_label_of(main),
        energy_level=energy_level,
    )


def _draw_fig3(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    title = f"Fig 3: {_fig34_title(FIG3_SETTINGS, _main(results))}"
    return _overview(results, title, with_reference=True)


def _draw_fig4(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    title = f"Fig 4: {_fig34_title(FIG4_SETTINGS, _main(results))}"
    return _overview(results, title, with_reference=False)


def _main(results: Mapping[str, SlewResult]) -> SlewResult:
    return next(iter(results.values()))


def tanh_unit_of(result: SlewResult) -> str:
    """The unit the run's smooth law fed its tanh arguments in (``rad`` or ``deg``)."""
    settings = result.metadata.get("controller_settings") or {}
    return str(settings.get("tanh_unit", "rad"))


def _fig34_title(settings: Mapping[str, float], result: SlewResult) -> str:
    return (
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = {settings['T1']:g} s, "
        f"α = {settings['alpha']:g}, β = {settings['beta']:g} "
        f"(tanh in {tanh_unit_of(result)}), {result.metadata['plant']} plant"
    )


def _draw_fig6(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    scenario = fig6_tracking()
    main = _main(results)
    title = (
        f"Fig 6: accelerating target, e0 = {math.degrees(scenario.initial_error):.1f} deg, "
        f"ė0 = {math.degrees(scenario.initial_error_rate):g} deg/s, "
        f"target acceleration {math.degrees(scenario.target_acceleration):g} deg/s² "
        f"(tanh in {tanh_unit_of(main)}), {main.metadata['plant']} plant"
    )
    return _overview(results, title, with_reference=True, energy_level=_tracking_level(main))


def _tracking_level(result: SlewResult) -> tuple[float, str]:
    """The static bending under the torque that keeps the whole spacecraft on the
    accelerating target, ``u = I theta_ddot_target`` (J, and its legend label)."""
    from spaceslew.params import SpacecraftParams
    from spaceslew.reference.modal import build_modal_model

    spacecraft = SpacecraftParams.from_dict(result.metadata["spacecraft"])
    torque = spacecraft.total_inertia * float(result.metadata["target"]["acceleration"])
    energy = build_modal_model(spacecraft).static_elastic_energy(torque)
    return energy, (
        f"static bending under the tracking\ntorque I·θ̈_target = {torque:.2f} N·m: {energy:.2g} J"
    )


def _draw_fig5(results: Mapping[str, SlewResult], options: FigureOptions) -> Figure:
    accelerating = rigid_reference(options.scenario(fig6_tracking()))
    accelerating = replace(
        accelerating,
        label=f"target accelerating at {math.degrees(accelerating.target_acceleration):g} deg/s²",
    )
    symmetric = replace(accelerating, target_acceleration=0.0, label="same start, fixed target")
    return plots.plot_intercept(accelerating, symmetric)


#: The paper's figures 2-6, in the order they are made.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "fig2",
        "smoothing functions: tanh(s/(1-α)) against sgn(s) for several α (eq 11), and the "
        "rise multiplier m(t) (eq 12) for the T1 of Figs 3 and 4",
        _no_runs,
        _draw_fig2,
    ),
    FigureSpec(
        "fig3",
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = 0.35 s, α = 0.93, β = 0.97, tanh in rad "
        "(docs/reproducing.md): control (rigid bang-bang of equal inertia dashed), elastic "
        "energy, phase plane with the switching line of eq (21)",
        _fig3_runs,
        _draw_fig3,
    ),
    FigureSpec(
        "fig4",
        f"{FIG34_ANGLE_DEG:g} deg rest-to-rest, T1 = 1.0 s, α = β = 0.92 (relaxed "
        "smoothing), tanh in rad; overlays (e.g. the LQR) drawn with it",
        _fig4_runs,
        _draw_fig4,
    ),
    FigureSpec(
        "fig5",
        "rigid-body intercept of an accelerating target (Fig 6 start): the two saturated "
        "parabolas are not symmetric about the switch point",
        _no_runs,
        _draw_fig5,
    ),
    FigureSpec(
        "fig6",
        "accelerating target intercept, e0 = -57.3 deg, ė0 = 2 deg/s, target acceleration "
        "5 deg/s², tanh in rad: control (exact rigid intercept dashed), elastic energy with "
        "the static bending under the tracking torque dotted, phase plane",
        _fig6_runs,
        _draw_fig6,
    ),
)


def _fig4_lqr(options: FigureOptions) -> Scenario:
    return options.scenario(rest_to_rest(FIG34_ANGLE_DEG, law="lqr-modal", settings={}))


#: Extra runs drawn on a figure: figure name -> (label, scenario) pairs.
OVERLAYS: dict[str, tuple[Overlay, ...]] = {"fig4": ((FIG4_LQR_LABEL, _fig4_lqr),)}
