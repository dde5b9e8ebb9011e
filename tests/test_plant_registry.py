"""The plant registry: every entry's builders take its options the same way, a batch run
honours them as a single run does, and no module outside the registry dispatches on a
plant's name."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import numpy as np
import pytest

from spaceslew.errors import ParameterError
from spaceslew.params import DEFAULT_SPACECRAFT
from spaceslew.sim.plant_registry import (
    BATCH_PLANTS,
    PLANT_TABLE,
    build_batch_plant,
    plant_entry,
    refuse_unused_options,
)
from spaceslew.sim.scenario import FIG3_SETTINGS, PLANTS, rest_to_rest

PACKAGE = Path(__file__).resolve().parents[1] / "spaceslew"
#: A comparison of a plant name: `plant == "modal"`, `"mujoco" not in plants`, ...
_NAMES = "|".join(re.escape(n) for n in PLANT_TABLE)
_COMPARISON = re.compile(rf'(==|!=)\s*"({_NAMES})"|"({_NAMES})"\s*(==|!=|not in|in)\s')
#: Files allowed to name a plant in a comparison: the registry and the two-body system's
#: own plants.
_ALLOWED = ("sim/plant_registry.py", "r2p2/")


@pytest.mark.parametrize("name", sorted(PLANT_TABLE))
def test_each_entry_builds_its_plant_with_its_options(name):
    """The classes exist, carry the entry's name and coordinates, and both forms take
    every option keyword the registry passes them (python-control's kwargs test)."""
    entry = PLANT_TABLE[name]
    forms = [entry.single_class()] + ([entry.batch_class()] if entry.batch else [])
    for cls in forms:
        assert cls.name == name
        assert cls.coordinate_name == entry.coordinate_name
        accepted = inspect.signature(cls).parameters
        assert set(entry.options.values()) <= set(accepted), cls
    if entry.batch:
        assert {"threads", "basis"} <= set(inspect.signature(entry.batch_class()).parameters)


@pytest.mark.parametrize("name", BATCH_PLANTS)
def test_the_modal_state_fact_is_the_batch_plants_own(name):
    """``batch_modal_state`` says what the batch class does: it takes the design modes a
    law reading the modal state needs, or refuses them in one line."""
    from spaceslew.params import IDEAL_HARDWARE
    from spaceslew.reference.modal import build_modal_model

    template = rest_to_rest(15.0).with_(plant=name)
    basis = build_modal_model(DEFAULT_SPACECRAFT)
    e0, rate0 = np.array([-np.radians(15.0)]), np.zeros(1)

    def build():
        crafts, hardware = [DEFAULT_SPACECRAFT], [IDEAL_HARDWARE]
        return build_batch_plant(template, crafts, hardware, e0, rate0, 1, basis, 10)

    if PLANT_TABLE[name].batch_modal_state:
        assert build().modal_state(basis)[0].shape[0] == 1
    else:
        with pytest.raises(ParameterError, match="modal projection"):
            build()


def test_the_tables_of_names_come_from_the_registry():
    assert PLANTS == tuple(PLANT_TABLE)
    assert BATCH_PLANTS == ("mujoco", "modal")
    with pytest.raises(ParameterError, match=r"plant must be one of .*'teleport'"):
        plant_entry("teleport")
    with pytest.raises(ParameterError, match="plant must be one of"):
        rest_to_rest(10.0, plant="teleport")
    with pytest.raises(ParameterError, match="has no batch form"):
        plant_entry("modal-rotating").batch_class()


def test_an_option_no_plant_of_the_run_takes_is_refused_in_one_line():
    with pytest.raises(ParameterError, match="MuJoCo's spring calibration") as caught:
        refuse_unused_options(["modal", "modal-rotating"], {"calibration": "none"}, "--x")
    assert "\n" not in str(caught.value)
    refuse_unused_options(["modal", "mujoco"], {"n_segments": 4}, "--n-segments")
    refuse_unused_options(["modal"], {"n_segments": None, "modal_method": "rk4"}, "[campaign]")


def test_a_batch_run_honours_the_calibration_as_a_single_run_does():
    """Uncalibrated springs (``calibration = "none"``) change the chain's frequencies, so
    the elastic energy differs from the default's; the batch gets the same as one run."""
    from spaceslew.sim.simulate import run
    from spaceslew.studies.batched import batch_metrics

    def scenario(calibration):
        return rest_to_rest(
            10.0, plant="mujoco", settings=dict(FIG3_SETTINGS), n_segments=3, duration=0.6,
            calibration=calibration,
        )  # fmt: skip

    plain, default = scenario("none"), scenario(None)
    rows = batch_metrics([plain, default], threads=1)
    assert rows[0] != rows[1]  # grouped apart: the option is part of the batch's key
    for row, alone in zip(rows, (run(plain), run(default)), strict=True):
        expected = alone.metrics()["max_elastic_energy"]
        assert row["max_elastic_energy"] == pytest.approx(expected, rel=1e-9)
    energies = [row["max_elastic_energy"] for row in rows]
    assert abs(energies[0] - energies[1]) > 1e-3 * max(energies)


def test_no_module_outside_the_registry_compares_a_plant_name():
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        relative = path.relative_to(PACKAGE).as_posix()
        if relative.startswith(_ALLOWED):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            if _COMPARISON.search(code):
                found.append(f"{relative}:{number}: {line.strip()}")
    assert not found, "\n".join(found)


@pytest.mark.parametrize("name", BATCH_PLANTS)
def test_every_batch_plant_provides_the_written_protocol(name):
    from spaceslew.sim.batch_plant import BatchPlant

    cls = plant_entry(name).batch_class()
    members = {m for m in vars(BatchPlant) if not m.startswith("_")}
    members |= set(BatchPlant.__annotations__)
    callables = [m for m in members if callable(getattr(BatchPlant, m, None))]
    assert all(callable(getattr(cls, m, None)) for m in callables), cls
    zero = np.zeros(2)
    plant = cls([DEFAULT_SPACECRAFT] * 2, zero, zero, 1e-3, **plant_entry(name).options_of(
        rest_to_rest(1.0, plant=name, n_segments=2)))  # fmt: skip
    assert all(hasattr(plant, m) for m in members - set(callables))


def test_one_sample_assembles_every_recorded_series():
    from spaceslew.sim.results import SERIES, series_sample

    row = series_sample(0.0, (1.0, 2.0), (0.5, 0.25), 3.0, 2.5, 4.0, 5.0, 6.0, (7, 8), (9, 10))
    assert set(row) == set(SERIES)
    assert (row["error"], row["error_rate"]) == (0.5, 1.75)
