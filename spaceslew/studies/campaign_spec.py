"""A Monte Carlo campaign, as read from TOML: :class:`CampaignSpec` and its dispersions.

.. code-block:: toml

    [campaign]
    samples = 1000
    seed = 7
    plant = "modal"            # "modal" | "mujoco"
    law = "smooth"             # a registered law, or a list of them
    angle_deg = 15.0           # or initial_error_deg / initial_error_rate_deg_s /
                               #    target_accel_deg_s2
    n_segments = 20            # MuJoCo only
    # optional: duration (s; default: the longest run's default duration),
    # control_dt (s), modal_method ("zoh" | "rk4"), chunk (runs per batch)
    [settings]                 # the laws' settings (optional; each law takes its keys)
    T1 = 0.35
    [spacecraft]               # the design (nominal) spacecraft, keys as in spacecraft files
    hub_inertia = 10.0
    [sensors]                  # the hardware as flown (optional): [structure], [actuator],
    attitude_noise = 1e-5      #    [sensors], keys as in spacecraft files
    [dispersions.flexural_rigidity]   # the plant's value per run; the law keeps the nominal
    kind = "uniform"           # "uniform" | "normal" | "truncnormal"
    relative = 0.2             # spread as a fraction of the nominal (or absolute = SI)
    # truncnormal: clip = 3.0 (sigmas)

A dispersion's spread is the half-width (uniform) or sigma (normal, truncnormal), either
``relative`` to the nominal value or ``absolute`` in SI units. The dispersible
parameters are the spacecraft's real-valued fields, the hardware's real-valued fields
named ``table.key`` (``[dispersions."sensors.attitude_noise"]``,
``"actuator.motor_time_constant"``, ``"structure.damping_ratio"``, ...; nominal values
from the hardware tables) and the initial state (``initial_error`` rad,
``initial_error_rate`` rad/s, ``target_acceleration`` rad/s^2; their nominal values come
from the ``[campaign]`` keys above, in degrees). With sensors that are not ideal, run
``i``'s sensor noise is seeded with its ``seed`` column (:meth:`CampaignSpec.run_seed`),
so every run sees its own noise and is reproduced alone.

Run ``i`` draws its values, in the sorted order of the parameter names, from
``numpy.random.default_rng(SeedSequence(seed).spawn(samples)[i])`` (the same stream as
``SeedSequence(seed, spawn_key=(i,))``, so a run is reproduced alone), truncated normals
by rejection.

Every rule is checked on reading, before any run: an unknown key or parameter, a
negative spread, a distribution that can give a non-physical value (a normal on a
positive parameter, a uniform or truncated normal reaching zero, a target acceleration
the actuator cannot follow), a non-positive sample count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from spaceslew.control.base import DEFAULT_CONTROL_DT
from spaceslew.control.registry import law_entry
from spaceslew.errors import ParameterError, require_finite, require_int, require_positive
from spaceslew.io.toml_file import read_toml
from spaceslew.params import (
    DEFAULT_SPACECRAFT,
    IDEAL_HARDWARE,
    Hardware,
    SpacecraftParams,
)
from spaceslew.params.hardware import MAX_DAMPING_RATIO
from spaceslew.sim.plant_registry import (
    BATCH_PLANTS,
    check_modal_method,
    plant_entry,
    refuse_unused_options,
)
from spaceslew.sim.scenario import Scenario
from spaceslew.studies.campaign_checks import check_runs, part_changes

__all__ = ["CAMPAIGN_PLANTS", "INITIAL_STATE", "CampaignSpec", "Dispersion", "load_spec"]

#: Plants a campaign runs on (batched): those with a batch form.
CAMPAIGN_PLANTS = BATCH_PLANTS
KINDS = ("uniform", "normal", "truncnormal")
#: Dispersible initial-state parameters and their units.
INITIAL_STATE = {
    "initial_error": "rad",
    "initial_error_rate": "rad/s",
    "target_acceleration": "rad/s^2",
}
_SPACECRAFT_FLOATS = tuple(
    f.name for f in fields(SpacecraftParams) if f.name not in SpacecraftParams.INTEGER
)
#: Dispersible hardware parameters, ``table.key``, and whether each may be zero... all
#: may: the hardware's real fields are non-negative or signed (never strictly positive).
_HARDWARE_FLOATS = (
    "structure.damping_ratio",
    *(
        f"{table}.{f.name}"
        for table in ("actuator", "sensors")
        for f in fields(getattr(IDEAL_HARDWARE, table))
        if f.name not in getattr(IDEAL_HARDWARE, table).INTEGER
        # a drawn sample period is almost never a whole multiple of the control period
        and f.name not in ("sample_period", "attitude_sample_period", "gyro_sample_period")
    ),
)
_CAMPAIGN_KEYS = frozenset(
    {
        "samples", "seed", "plant", "law", "angle_deg", "initial_error_deg",
        "initial_error_rate_deg_s", "target_accel_deg_s2", "n_segments", "duration",
        "control_dt", "modal_method", "chunk",
    }
)  # fmt: skip
_TABLES = frozenset({"campaign", "settings", "spacecraft", "dispersions", *Hardware.TABLES})
DEFAULT_TRUNCATION_SIGMAS = 3.0
DEFAULT_CHUNK = 256


@dataclass(frozen=True)
class Dispersion:
    """One parameter's distribution around its nominal value (SI units).

    Attributes:
        parameter: the dispersed parameter.
        kind: ``"uniform"``, ``"normal"`` or ``"truncnormal"``.
        spread: half-width (uniform) or sigma (the normals), SI units.
        clip: truncnormal only: the truncation, in sigmas.
    """

    parameter: str
    kind: str
    spread: float
    clip: float = DEFAULT_TRUNCATION_SIGMAS

    def bounds(self, nominal: float) -> tuple[float, float]:
        """The range of values this distribution can give (±inf for a normal)."""
        reach = {"uniform": self.spread, "normal": math.inf}.get(
            self.kind, self.clip * self.spread
        )
        return nominal - reach, nominal + reach

    def draw(self, rng: np.random.Generator, nominal: float) -> float:
        """One value."""
        if self.kind == "uniform":
            return float(nominal + self.spread * rng.uniform(-1.0, 1.0))
        while True:
            z = float(rng.standard_normal())
            if self.kind == "normal" or abs(z) <= self.clip:
                return nominal + self.spread * z


def _dispersion(name: str, table: Any, nominal: float) -> Dispersion:
    where = f"[dispersions.{name}]"
    if not isinstance(table, dict):
        raise ParameterError(f"{where} must be a table, got {table!r}")
    unknown = sorted(set(table) - {"kind", "relative", "absolute", "clip"})
    if unknown:
        raise ParameterError(f"{where}: unknown key(s) {unknown}")
    kind = table.get("kind")
    if kind not in KINDS:
        raise ParameterError(f"{where}: kind must be one of {list(KINDS)}, got {kind!r}")
    if ("relative" in table) == ("absolute" in table):
        raise ParameterError(f"{where}: give exactly one of relative or absolute")
    key = "relative" if "relative" in table else "absolute"
    spread = require_positive(f"{where} {key} (the spread)", table[key], allow_zero=True)
    if key == "relative":
        spread *= abs(nominal)
    clip = DEFAULT_TRUNCATION_SIGMAS
    if "clip" in table:
        if kind != "truncnormal":
            raise ParameterError(f"{where}: clip is for kind = 'truncnormal' only")
        clip = require_positive(f"{where} clip (sigmas)", table["clip"])
    return Dispersion(name, kind, spread, clip)


def _check_physical(dispersion: Dispersion, nominal: float, design: SpacecraftParams) -> None:
    name = dispersion.parameter
    low, high = dispersion.bounds(nominal)
    if name == "target_acceleration":
        worst = max(abs(low), abs(high)) * design.total_inertia
        if not worst < design.max_torque:
            raise ParameterError(
                f"[dispersions.{name}] reaches |a| = {max(abs(low), abs(high))!r} rad/s^2, "
                f"which needs |I a| = {worst!r} N*m >= u0 = {design.max_torque!r} N*m"
            )
    elif name in _HARDWARE_FLOATS:
        _check_hardware_bounds(dispersion, nominal, low, high)
    elif name in _SPACECRAFT_FLOATS:
        positive = name not in SpacecraftParams.NON_NEGATIVE
        if low < 0.0 or (positive and low == 0.0):
            rule = "> 0" if positive else ">= 0"
            raise ParameterError(
                f"[dispersions.{name}] ({dispersion.kind}) can give {low!r}, but {name} must "
                f"be {rule}: narrow it, or use kind = 'truncnormal' with a clip"
            )


def _check_hardware_bounds(
    dispersion: Dispersion, nominal: float, low: float, high: float
) -> None:
    table, key = dispersion.parameter.split(".")
    signed = key in getattr(IDEAL_HARDWARE, table).SIGNED
    if not signed and low < 0.0:
        fix = (
            f"a spread about a nominal 0 always reaches below it: set [{table}] {key} to "
            "at least the spread"
            if nominal == 0.0
            else "narrow it, or use kind = 'truncnormal' with a clip"
        )
        raise ParameterError(
            f"[dispersions.{dispersion.parameter!r}] ({dispersion.kind}) can give {low!r}, but "
            f"{key} must be >= 0: {fix}"
        )
    if key == "damping_ratio" and not high < MAX_DAMPING_RATIO:
        raise ParameterError(
            f"[dispersions.{dispersion.parameter!r}] ({dispersion.kind}) can give {high!r}, but "
            f"damping_ratio must be < {MAX_DAMPING_RATIO:g}: narrow it"
        )


def _hardware_nominal(hardware: Hardware, parameter: str) -> float:
    table, key = parameter.split(".")
    value = getattr(getattr(hardware, table), key)
    if key == "damping_ratio":
        if len(value) != 1:
            raise ParameterError(
                f"[dispersions.{parameter!r}] needs one damping_ratio for every mode in "
                f"[structure], got {list(value)}"
            )
        return float(value[0])
    return float(value)


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign (module docstring). Angles in rad; the TOML's degrees converted."""

    samples: int
    seed: int
    plant: str
    laws: tuple[str, ...]
    design: SpacecraftParams
    initial: dict[str, float]  # INITIAL_STATE -> nominal value, SI
    dispersions: tuple[Dispersion, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    n_segments: int | None = None
    duration: float | None = None
    control_dt: float = DEFAULT_CONTROL_DT
    modal_method: str = "zoh"
    chunk: int = DEFAULT_CHUNK
    source: dict[str, Any] = field(default_factory=dict)  # the TOML document, as read
    hardware: Hardware = IDEAL_HARDWARE  # the nominal hardware as flown
    force: bool = False  # past the wall-time limit (the command's --force)

    def nominal(self, parameter: str) -> float:
        """The nominal value (SI) of a dispersible parameter."""
        if parameter in INITIAL_STATE:
            return self.initial[parameter]
        if parameter in _HARDWARE_FLOATS:
            return _hardware_nominal(self.hardware, parameter)
        return float(getattr(self.design, parameter))

    @property
    def parameters(self) -> tuple[str, ...]:
        """The dispersed parameters, in drawing order (sorted)."""
        return tuple(d.parameter for d in self.dispersions)

    def law_settings(self, law: str) -> dict[str, Any]:
        """The ``[settings]`` that ``law`` takes (each law takes its own keys)."""
        return {k: v for k, v in self.settings.items() if k in law_entry(law).settings}

    def run_rng(self, index: int) -> np.random.Generator:
        """Run ``index``'s generator: ``SeedSequence(seed).spawn(samples)[index]``."""
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(index,)))

    def run_seed(self, index: int) -> int:
        """A 32-bit fingerprint of run ``index``'s seed sequence (the ``seed`` column)."""
        sequence = np.random.SeedSequence(self.seed, spawn_key=(index,))
        return int(sequence.generate_state(1, np.uint32)[0])

    def draw(self, index: int) -> dict[str, float]:
        """Run ``index``'s value of every dispersed parameter (SI)."""
        rng = self.run_rng(index)
        return {d.parameter: d.draw(rng, self.nominal(d.parameter)) for d in self.dispersions}

    def spacecraft_of(self, values: dict[str, float]) -> SpacecraftParams:
        """The plant's spacecraft of a run whose dispersed values are ``values``."""
        craft = {k: v for k, v in values.items() if k in _SPACECRAFT_FLOATS}
        return replace(self.design, **craft) if craft else self.design

    def hardware_of(self, index: int, values: dict[str, float]) -> Hardware:
        """Run ``index``'s hardware: the nominal with its dispersed ``values``, and, for
        sensors that are not ideal, the run's own noise seed (module docstring)."""
        parts = {}
        for table in Hardware.TABLES:
            nominal = getattr(self.hardware, table)
            changes = part_changes(table, values)
            if table == "sensors" and not nominal.is_ideal:
                changes["seed"] = self.run_seed(index)
            parts[table] = replace(nominal, **changes) if changes else nominal
        return Hardware(**parts)

    def nominal_scenario(self, law: str, duration: float) -> Scenario:
        """``law`` on the nominal spacecraft, hardware and initial state (no draw)."""
        return Scenario(
            spacecraft=self.design,
            hardware=self.hardware,
            plant=self.plant,
            law=law,
            settings=self.law_settings(law),
            n_segments=self.n_segments,
            duration=duration,
            control_dt=self.control_dt,
            design=self.design,
            modal_method=self.modal_method,
            force=self.force,
            **self.initial,
        )

    def scenario(self, index: int, law: str, duration: float) -> Scenario:
        """Run ``index`` of ``law`` on the single-run path (:func:`spaceslew.sim.run`)."""
        values = self.draw(index)
        state = {k: values[k] for k in self.initial if k in values}
        return self.nominal_scenario(law, duration).with_(
            spacecraft=self.spacecraft_of(values),
            hardware=self.hardware_of(index, values),
            **state,
        )

    def with_overrides(self, **changes: Any) -> CampaignSpec:
        """A copy with command-line overrides (``plant``, ``laws``, ``samples``, ``chunk``,
        ``force``)."""
        spec = replace(self, **{k: v for k, v in changes.items() if v is not None})
        _check_spec(spec)
        return spec


def _initial_state(table: dict[str, Any]) -> dict[str, float]:
    if "angle_deg" in table and "initial_error_deg" in table:
        raise ParameterError("[campaign]: give angle_deg or initial_error_deg, not both")
    if "initial_error_deg" in table:
        error = math.radians(require_finite("initial_error_deg", table["initial_error_deg"]))
    else:
        error = -math.radians(require_finite("angle_deg", table.get("angle_deg", 15.0)))
    rate = require_finite("initial_error_rate_deg_s", table.get("initial_error_rate_deg_s", 0.0))
    accel = require_finite("target_accel_deg_s2", table.get("target_accel_deg_s2", 0.0))
    return {
        "initial_error": error,
        "initial_error_rate": math.radians(rate),
        "target_acceleration": math.radians(accel),
    }


def _laws(value: Any) -> tuple[str, ...]:
    laws = (value,) if isinstance(value, str) else value
    if not isinstance(laws, list | tuple) or not laws:
        raise ParameterError(f"[campaign] law must be a law name or a list of them, got {value!r}")
    return tuple(laws)


def _check_spec(spec: CampaignSpec) -> None:
    require_int("samples", spec.samples, minimum=1)
    require_int("chunk", spec.chunk, minimum=1)
    plant_entry(spec.plant, CAMPAIGN_PLANTS)
    taken: set[str] = set()
    for law in spec.laws:
        taken |= law_entry(law).settings
    unknown = sorted(set(spec.settings) - taken)
    if unknown:
        raise ParameterError(f"[settings]: no law of {list(spec.laws)} takes {unknown}")
    check_modal_method(spec.modal_method)
    if len(set(spec.laws)) != len(spec.laws):
        twice = sorted({law for law in spec.laws if spec.laws.count(law) > 1})
        raise ParameterError(f"[campaign] law lists {twice} more than once; list each law once")
    refuse_unused_options([spec.plant], {"n_segments": spec.n_segments}, "[campaign]")
    moving = spec.initial["initial_error_rate"] != 0.0 or "initial_error_rate" in spec.parameters
    resting = [law for law in spec.laws if law_entry(law).rest_to_rest]
    if moving and resting:
        raise ParameterError(
            f"{resting} are rest-to-rest laws: the initial error rate must be 0 rad/s in every "
            "run (no initial_error_rate_deg_s, no dispersion of initial_error_rate)"
        )
    accel = spec.initial["target_acceleration"]
    if not abs(accel) * spec.design.total_inertia < spec.design.max_torque:
        raise ParameterError(f"target_accel_deg_s2 = {math.degrees(accel)!r}: |I a| >= u0")
    check_runs(spec, spec.duration)


def spec_from_document(document: dict[str, Any]) -> CampaignSpec:
    """The campaign of a parsed TOML document (module docstring)."""
    extra = sorted(set(document) - _TABLES)
    if extra or "campaign" not in document:
        shown = f"unknown table(s): {_few(extra)}" if extra else "it has no [campaign]"
        raise ParameterError(
            f"a campaign needs a [campaign] table and may have {sorted(_TABLES - {'campaign'})}; "
            f"{shown}"
        )
    for name in ("campaign", "settings", "spacecraft", "dispersions"):
        if name in document and not isinstance(document[name], dict):
            raise ParameterError(f"[{name}] must be a table, got {document[name]!r:.60}")
    table = document["campaign"]
    unknown = sorted(set(table) - _CAMPAIGN_KEYS)
    if unknown:
        raise ParameterError(
            f"[campaign]: unknown key(s) {_few(unknown)}; valid: {sorted(_CAMPAIGN_KEYS)}"
        )
    design = (
        SpacecraftParams.from_dict(document.get("spacecraft", {}))
        if ("spacecraft" in document)
        else DEFAULT_SPACECRAFT
    )
    hardware = Hardware.from_dict({k: v for k, v in document.items() if k in Hardware.TABLES})
    initial = _initial_state(table)
    dispersions = []
    for name, entry in sorted(document.get("dispersions", {}).items()):
        if name in INITIAL_STATE:
            nominal = initial[name]
        elif name in _HARDWARE_FLOATS:
            nominal = _hardware_nominal(hardware, name)
        elif name in _SPACECRAFT_FLOATS:
            nominal = float(getattr(design, name))
        else:
            valid = sorted((*_SPACECRAFT_FLOATS, *INITIAL_STATE, *_HARDWARE_FLOATS))
            raise ParameterError(f"unknown dispersed parameter {name!r}; dispersible: {valid}")
        dispersion = _dispersion(name, entry, nominal)
        _check_physical(dispersion, nominal, design)
        dispersions.append(dispersion)
    n_segments = table.get("n_segments")
    spec = CampaignSpec(
        samples=table.get("samples", 0),
        seed=require_int("seed", table.get("seed", 0), minimum=0),
        plant=table.get("plant", "modal"),
        laws=_laws(table.get("law", "smooth")),
        design=design,
        initial=initial,
        dispersions=tuple(dispersions),
        settings=dict(document.get("settings", {})),
        n_segments=None
        if n_segments is None
        else require_int("n_segments", n_segments, minimum=1),
        duration=None
        if "duration" not in table
        else require_positive("duration", table["duration"]),
        control_dt=require_positive("control_dt", table.get("control_dt", DEFAULT_CONTROL_DT)),
        modal_method=table.get("modal_method", "zoh"),
        chunk=table.get("chunk", DEFAULT_CHUNK),
        source=document,
        hardware=hardware,
    )
    _check_spec(spec)
    return spec


def _few(names: list[str], most: int = 5) -> str:
    """``names`` for an error line: the first ``most`` and how many more."""
    shown = ", ".join(repr(n[:40]) for n in names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and check a campaign TOML file (one-line :class:`ParameterError` if bad)."""
    return spec_from_document(read_toml(path, "campaign"))
