"""What a figure is: :class:`FigureSpec` (its runs and its draw function) and the
:class:`FigureOptions` every figure is made with.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from spaceslew.control.intercept import RigidIntercept
from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT, SpacecraftParams
from spaceslew.sim.results import SlewResult
from spaceslew.sim.scenario import PLANTS, Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "Draw",
    "FigureOptions",
    "FigureSpec",
    "Overlay",
    "Runner",
    "Runs",
    "rigid_reference",
    "rigid_reference_of",
]

#: --quick: control period (s) and run length as a multiple of the rigid time plus a
#: margin (s). Enough to see the manoeuvre and the start of settling; for tests.
QUICK_CONTROL_DT = 2e-3


QUICK_DURATION_FACTOR = 1.6


QUICK_DURATION_MARGIN_S = 1.5


def rigid_reference(scenario: Scenario) -> RigidIntercept:
    """The exact rigid bang-bang of a scenario's start, on its plant's total inertia."""
    return RigidIntercept(
        scenario.initial_error,
        scenario.initial_error_rate,
        scenario.spacecraft.total_inertia,
        scenario.spacecraft.max_torque,
        scenario.target_acceleration,
    )


def rigid_reference_of(result: SlewResult) -> RigidIntercept:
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


@dataclass(frozen=True)
class FigureOptions:
    """How to make the figures.

    Attributes:
        plant: ``"mujoco"`` or ``"modal"``.
        quick: shorter runs at a coarser control period (:data:`QUICK_CONTROL_DT`).
        spacecraft: the spacecraft of every run.
        n_segments: MuJoCo segments per appendage (None: the model default).
        replays: also write ``replay.rrd`` beside every run.
        force: run even if the figures' estimated wall time is above the limit.
    """

    plant: str = "mujoco"
    quick: bool = False
    spacecraft: SpacecraftParams = DEFAULT_SPACECRAFT
    n_segments: int | None = None
    replays: bool = True
    force: bool = False

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise ParameterError(f"plant must be one of {list(PLANTS)}, got {self.plant!r}")

    def scenario(self, base: Scenario) -> Scenario:
        """``base`` on these options' plant and spacecraft (shortened if ``quick``)."""
        scenario = base.with_(
            plant=self.plant,
            spacecraft=self.spacecraft,
            n_segments=self.n_segments,
            force=self.force or base.force,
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


#: Runs one scenario, called as ``runner(scenario, progress=bool)`` (progress: a bar on stderr).
Runner = Callable[..., SlewResult]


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


#: An extra run drawn on a figure: (label, options -> scenario).
Overlay = tuple[str, Callable[[FigureOptions], Scenario]]
