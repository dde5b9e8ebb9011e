"""Every plant by name, in one explicit table: :data:`PLANT_TABLE`.

=================  ==============================================  ==========  ===========
name               what it is                                      batch form  coordinates
=================  ==============================================  ==========  ===========
``mujoco``         the MJCF spacecraft stepped through dm_control  yes         ``qpos``
                   (:class:`~spaceslew.sim.plants.MujocoPlant`;
                   batch: ``mujoco.batch``)
``modal``          the paper's truncated linear modal model        yes         ``eta``
                   (exact ZOH or RK4)
``modal-rotating`` the modal model with the first-order effect of  no          ``eta``
                   the hub rate (centrifugal stiffening)
=================  ==============================================  ==========  ===========

An entry (:class:`PlantEntry`) says how to build the plant for one run and for a batch
(the classes, by import path: this module imports neither MuJoCo nor dm_control, so the
command line can list the plants), the name of its generalised coordinates, the cost
estimate of a run (:mod:`spaceslew.sim.cost`), and the scenario options it accepts
(``n_segments``, ``calibration``, ``modal_method``: :class:`~spaceslew.sim.scenario.Scenario`
fields) with the constructor keyword each becomes. :func:`build_plant` and
:func:`build_batch_plant` hand a plant its options the same way, so an option reaches a
batch exactly as it reaches a single run. A scenario may carry options its plant does not
take (a study moves one scenario between plants); an option given where no plant of the
run takes it is refused by :func:`refuse_unused_options`, in one line.

The batch interface every batch plant provides is :class:`~spaceslew.sim.batch_plant.BatchPlant`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.models.segments import DEFAULT_N_SEGMENTS
from spaceslew.params import Hardware, SpacecraftParams
from spaceslew.sim.cost import RunCost, batch_run_cost, chain_cost, check_cost, wall_limit_s

__all__ = [
    "BATCH_PLANTS",
    "MODAL_METHODS",
    "PLANT_NAMES",
    "PLANT_TABLE",
    "PlantEntry",
    "build_batch_plant",
    "build_plant",
    "check_modal_method",
    "modal_substeps",
    "plant_entry",
    "refuse_unused_options",
]

#: The modal plants' discretisations: the exact zero-order hold, or RK4 substeps.
MODAL_METHODS = ("zoh", "rk4")


@dataclass(frozen=True)
class PlantEntry:
    """One plant of :data:`PLANT_TABLE`.

    Attributes:
        name: the plant's name (``Scenario.plant``, ``--plant``).
        summary: one line: what it is.
        single: ``"module:Class"`` of the single-run plant
            (:class:`~spaceslew.sim.plants.Plant`).
        batch: ``"module:Class"`` of the batch plant
            (:class:`~spaceslew.sim.batch_plant.BatchPlant`), or None: no batch form.
        coordinate_name: the generalised coordinates a result records (``qpos``, ``eta``).
        options: the scenario options the plant accepts, each with the constructor
            keyword of both its forms it becomes.
        structure_cost: the cost estimate before the build: a lower bound of a run's cost
            from the parameters alone (``(spacecraft, options, control steps,
            control_dt)``; :mod:`spaceslew.sim.cost`), or None for a plant cheap to build
            (a built plant's cost is :func:`~spaceslew.sim.cost.plant_cost`, from its own
            timestep).
        batch_modal_state: the batch form reports the modal coordinates (a law that reads
            them, ``needs_modal_state``, batches on it).
    """

    name: str
    summary: str
    single: str
    batch: str | None
    coordinate_name: str
    options: Mapping[str, str]
    structure_cost: Callable[[SpacecraftParams, Mapping[str, Any], int, float], RunCost] | None
    batch_modal_state: bool = False

    def options_of(self, scenario: Any) -> dict[str, Any]:
        """The constructor keywords of ``scenario``'s options this plant accepts."""
        return {keyword: getattr(scenario, field) for field, keyword in self.options.items()}

    def single_class(self) -> type:
        return _resolve(self.single)

    def batch_class(self) -> type:
        if self.batch is None:
            raise ParameterError(
                f"the {self.name} plant has no batch form; plants with one: {list(BATCH_PLANTS)}"
            )
        return _resolve(self.batch)


def _resolve(path: str) -> type:
    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


def _chain_bound(
    craft: SpacecraftParams, options: Mapping[str, Any], control_steps: int, control_dt: float
) -> RunCost:
    from spaceslew.models.mjcf import spacecraft_beam  # MuJoCo: not at import

    n_segments = options["n_segments"] or DEFAULT_N_SEGMENTS
    beam = spacecraft_beam(craft)
    return chain_cost(control_steps, control_dt, craft.n_appendages, n_segments, beam)


#: Every plant, by name (module docstring).
PLANT_TABLE: Mapping[str, PlantEntry] = MappingProxyType(
    {
        "mujoco": PlantEntry(
            "mujoco",
            "the MJCF spacecraft (rigid segments, spring hinges) through dm_control",
            "spaceslew.sim.plants:MujocoPlant",
            "spaceslew.sim.batch_mujoco:BatchMujocoPlant",
            "qpos",
            MappingProxyType({"n_segments": "n_segments", "calibration": "calibration"}),
            _chain_bound,
        ),
        "modal": PlantEntry(
            "modal",
            "the paper's truncated linear modal model (eqs 1-5)",
            "spaceslew.sim.plants:ModalReferencePlant",
            "spaceslew.sim.batch_modal:BatchModalPlant",
            "eta",
            MappingProxyType({"modal_method": "method"}),
            None,
            batch_modal_state=True,
        ),
        "modal-rotating": PlantEntry(
            "modal-rotating",
            "the modal model with the hub rate's first-order effect on the appendages",
            "spaceslew.sim.plants:RotatingReferencePlant",
            None,
            "eta",
            MappingProxyType({}),
            None,
        ),
    }
)
#: The plants' names, in table order.
PLANT_NAMES = tuple(PLANT_TABLE)
#: The plants with a batch form.
BATCH_PLANTS = tuple(name for name, entry in PLANT_TABLE.items() if entry.batch is not None)
#: Every option an entry may accept: its value when not given, and what it sets.
_OPTIONS = {
    "n_segments": (None, "MuJoCo's segments per appendage"),
    "calibration": (None, "MuJoCo's spring calibration"),
    "modal_method": ("zoh", "the modal model's integrator"),
}


def plant_entry(name: str, among: Sequence[str] = PLANT_NAMES) -> PlantEntry:
    """The entry of plant ``name``, one of ``among`` (default: every plant); else a
    one-line ParameterError listing them."""
    if name not in among or name not in PLANT_TABLE:
        raise ParameterError(f"plant must be one of {list(among)}, got {name!r}")
    return PLANT_TABLE[name]


def refuse_unused_options(plants: Iterable[str], options: Mapping[str, Any], where: str) -> None:
    """Refuse an option given (not at its default) that no plant of ``plants`` accepts: it
    would be ignored. ``where`` names how it was given (``--n-segments``, ``[campaign]``).
    A name outside the table (the two-body system's own ``rigid``, ``none``) takes none."""
    names = sorted(set(plants))
    for option, value in options.items():
        default, sets = _OPTIONS[option]
        if value == default:
            continue
        if not any(option in PLANT_TABLE[n].options for n in names if n in PLANT_TABLE):
            takers = [n for n, e in PLANT_TABLE.items() if option in e.options]
            raise ParameterError(
                f"{where} {option} = {value!r} sets {sets}, but this run uses only the "
                f"{' and '.join(names)} plant (drop it, or choose the {takers[0]} plant)"
            )


def check_modal_method(method: str) -> str:
    """``method`` if it is one of :data:`MODAL_METHODS`; else a one-line ParameterError."""
    if method not in MODAL_METHODS:
        raise ParameterError(f"modal method must be 'zoh' or 'rk4', got {method!r}")
    return method


def modal_substeps(omega_max: float, control_dt: float, method: str) -> int:
    """Integrator steps per control period of a modal plant whose highest mode is
    ``omega_max`` rad/s: 1 for the exact ZOH, else RK4's stable count
    (:func:`spaceslew.reference.rk4.rk4_substeps`)."""
    from spaceslew.reference.rk4 import rk4_substeps

    if check_modal_method(method) == "zoh":
        return 1
    return rk4_substeps(omega_max, control_dt)


def _hardware_parts(hardware: Hardware) -> dict[str, Any]:
    return {name: getattr(hardware, name) for name in Hardware.TABLES}


def build_plant(scenario: Any, target: Any) -> Any:
    """The single-run plant of ``scenario`` (a :class:`~spaceslew.sim.scenario.Scenario`)
    toward ``target`` (:class:`~spaceslew.control.base.Target`), with its options and
    hardware."""
    entry = plant_entry(scenario.plant)
    return entry.single_class()(
        scenario.spacecraft,
        target,
        scenario.initial_error,
        scenario.initial_error_rate,
        scenario.control_dt,
        **entry.options_of(scenario),
        **_hardware_parts(scenario.hardware),
    )


def build_batch_plant(
    template: Any, crafts: Sequence[SpacecraftParams], hardware: Sequence[Hardware],
    e0: Any, rate0: Any, threads: int | None, basis: Any, control_steps: int,
) -> Any:  # fmt: skip
    """The batch plant of runs flying ``crafts`` with ``hardware`` from ``e0``, ``rate0``
    (rad, rad/s per run), with ``template``'s plant, control period and options (exactly
    as :func:`build_plant` gives them to a single run). ``threads``: MuJoCo's; ``basis``:
    the design modes a law that needs the modal state reads. Once built, the costliest
    run is checked as a single run is (damping can shorten the timestep;
    ``template.force`` lifts the wall-time limit), for ``control_steps`` periods."""
    entry = plant_entry(template.plant)
    parts = {part: [getattr(h, part) for h in hardware] for part in Hardware.TABLES}
    plant = entry.batch_class()(
        crafts, e0, rate0, template.control_dt, threads=threads, basis=basis,
        **entry.options_of(template), **parts,
    )  # fmt: skip
    check_cost(batch_run_cost(plant, control_steps), wall_limit_s(template.force))
    return plant
