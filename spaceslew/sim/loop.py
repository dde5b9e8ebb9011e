"""The sampled closed loop shared by every system, and what every run records.

At every control step k (t_k = k * control_dt) the controller is called with the
plant's measurement, its command is recorded and then held over [t_k, t_k+1)
(zero-order hold). Sample 0 is the initial state; the last sample's command is the one
the controller would apply next (it is not simulated).
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import metadata as importlib_metadata
from typing import Any

import numpy as np

import spaceslew
from spaceslew.control.base import max_stable_step
from spaceslew.errors import ParameterError
from spaceslew.io.progress import simulated_time_bar
from spaceslew.sim.plants import PlantSample

__all__ = [
    "MAX_CONTROL_STEPS",
    "MIN_CONTROL_STEPS_PER_MANOEUVRE",
    "check_control_period",
    "check_sampled_stability",
    "closed_loop",
    "control_steps",
    "discretisation",
    "package_versions",
    "progress_reporter",
]

#: Control steps between two progress reports of a run (a report costs ~1 us; a MuJoCo
#: control step ~50 us, a modal one ~1.5 us).
PROGRESS_EVERY = 500

#: Most control steps one run may take (a result holds every sample in memory:
#: 2e6 steps at 1 kHz is 2000 s of simulated time, ~1.4 GB of qpos at 20 segments).
MAX_CONTROL_STEPS = 2_000_000


def control_steps(duration: float, control_dt: float) -> int:
    """Control steps of a run of ``duration`` s at period ``control_dt`` s (validated)."""
    n_steps = round(duration / control_dt)
    if n_steps < 1:
        raise ParameterError(
            f"duration {duration} s is shorter than one control period {control_dt} s"
        )
    if n_steps > MAX_CONTROL_STEPS:
        raise ParameterError(
            f"duration {duration} s at control period {control_dt} s is {n_steps} steps; "
            f"at most {MAX_CONTROL_STEPS} are allowed (shorten the run or coarsen the period)"
        )
    return n_steps


#: Fewest control periods in the rigid-body minimum time t_rigid: a switch is placed to
#: within one period, so coarser periods misplace it by more than 5 % of the manoeuvre.
MIN_CONTROL_STEPS_PER_MANOEUVRE = 20


def check_control_period(control_dt: float, t_rigid: float) -> None:
    """Refuse a control period ``control_dt`` (s) too coarse for a manoeuvre of ``t_rigid`` s.

    A run with no manoeuvre (``t_rigid = 0``: starting on target) has no such limit.
    """
    most = t_rigid / MIN_CONTROL_STEPS_PER_MANOEUVRE
    if t_rigid > 0.0 and control_dt > most:
        raise ParameterError(
            f"control_dt = {control_dt:g} s cannot resolve a manoeuvre of t_rigid = "
            f"{t_rigid:.4g} s: at most t_rigid / {MIN_CONTROL_STEPS_PER_MANOEUVRE} = "
            f"{most:.3g} s"
        )


def check_sampled_stability(controller: Any, control_dt: float, allow_unstable: bool) -> None:
    """Refuse a planned law whose sampled form is unstable at ``control_dt`` (s).

    Unless ``allow_unstable``: a study of the instability itself may ask for it.
    """
    limit = max_stable_step(controller)
    if control_dt > limit and not allow_unstable:
        raise ParameterError(
            f"law {controller.name!r} sampled at control_dt = {control_dt:g} s is unstable: "
            f"max_stable_step() = {limit:.3g} s (shorten --control-dt, change the settings, "
            "or pass --allow-unstable)"
        )


def closed_loop(
    plant: Any,
    n_steps: int,
    begin: Callable[[float, Any], None],
    decide: Callable[[float, Any], Any],
    record: Callable[[int, float, Any, Any, PlantSample], None],
    observe: Callable[[Any], Any] = lambda measurement: measurement,
    on_progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """The sampled loop shared by every slew (one body or two).

    After ``plant.reset()``, ``begin(t0, measurement)`` plans; then at each of the
    ``n_steps + 1`` samples ``decide(t, measurement)`` gives the command held over the
    next control period, ``record(k, t, measurement, command, sample)`` stores the
    sample, and the plant steps (not after the last sample). ``observe`` turns what the
    plant reports into what the controller sees. ``on_progress(fraction)`` is told the
    fraction of the steps done every :data:`PROGRESS_EVERY` steps and at the end.
    Returns the generalised coordinates, one row per sample.
    """
    measurement = observe(plant.reset())
    begin(plant.time(), measurement)
    rows = []
    for k in range(n_steps + 1):
        t = plant.time()
        command = decide(t, measurement)
        sample = plant.sample()
        record(k, t, measurement, command, sample)
        rows.append(sample.coordinates)
        if k < n_steps:
            measurement = observe(plant.step(command))
        if on_progress is not None and (k % PROGRESS_EVERY == 0 or k == n_steps):
            on_progress(k / n_steps)
    return np.asarray(rows)


def progress_reporter(
    progress: bool | Callable[[float], None], duration_s: float, desc: str
) -> tuple[Callable[[float], None] | None, Callable[[], None]]:
    """``(on_progress, close)`` for :func:`closed_loop` from a run's ``progress`` argument:
    ``True`` draws a bar of simulated time on stderr (:mod:`spaceslew.io.progress`), a
    callable is passed the fraction done, ``False`` reports nothing."""
    if callable(progress):
        return progress, lambda: None
    if not progress:
        return None, lambda: None
    bar = simulated_time_bar(duration_s, desc)

    def on_progress(fraction: float) -> None:
        bar.update(fraction * duration_s - bar.n)

    return on_progress, bar.close


def package_versions() -> dict[str, str]:
    versions = {"spaceslew": spaceslew.__version__}
    for dist in ("mujoco", "dm-control", "numpy", "scipy"):
        try:
            versions[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            versions[dist] = "not installed"
    return versions


def discretisation(plant: Any, duration: float) -> dict[str, Any]:
    """What every run records of how it was discretised: ``n_segments``, the integrator's
    ``timestep`` (s), the ``control_dt`` (s) and the ``duration`` (s)."""
    return {
        "n_segments": plant.n_segments,
        "timestep": plant.timestep,
        "control_dt": plant.control_dt,
        "duration": duration,
    }
