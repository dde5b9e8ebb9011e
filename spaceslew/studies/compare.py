"""The laws side by side: the same spacecraft, slew and plant for every law.

:func:`compare` runs the entries of :data:`DEFAULT_ENTRIES` (bang-bang, the smooth law
with the paper's Fig 3 and Fig 4 settings and with tuned settings, the terminal LQR, the
ZV and ZVD shaped bang-bang, the open-loop time-optimal and robust time-optimal profiles
and the closed-loop tracked time-optimal law) from one base
:class:`~spaceslew.sim.scenario.Scenario` and tabulates, for each, the settle time and
its ratio to the rigid-body minimum time ``t_rigid`` (eq 10), the residual elastic energy
(at the settle time) and its ratio to bang-bang's, the peak torque and the torque sign
changes (metrics of :mod:`spaceslew.sim.results`). The project's goal,
:data:`GOAL_SETTLE_RATIO` and :data:`GOAL_ENERGY_RATIO`, is printed with the table.

The runs go over the machine's cores through :func:`spaceslew.studies.parallel.run_parallel`.

Measured (15 deg, default spacecraft, ``spaceslew compare --plant modal`` and
``--plant mujoco``, the two agree to 1 ms in settle time): bang-bang 4.74 s (1.87
t_rigid, it chatters), smooth Fig 3 7.25 s, Fig 4 7.81 s, tuned smooth 4.55 s (1.80
t_rigid, energy ratio 7.8e-4), LQR 3.45 s (1.36), ZV 3.15 s (1.24, the one row that meets
the goal), ZVD 3.75 s (1.48).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.io.table import format_table as text_table
from spaceslew.sim.results import SETTLE_RULE, SlewResult, format_metric, save_result
from spaceslew.sim.scenario import FIG3_SETTINGS, FIG4_SETTINGS, Scenario
from spaceslew.studies.parallel import run_parallel, simulate

#: The project's goal: settle within 1.3 t_rigid ...
GOAL_SETTLE_RATIO = 1.3
#: ... with a residual elastic energy at most 1e-3 of bang-bang's.
GOAL_ENERGY_RATIO = 1e-3
#: Flexible modes the compared ZV / ZVD shapers cancel. A first-mode-only shaper
#: leaves the second mode (4.2 Hz on the default spacecraft) ringing with about
#: 9e-4 J (measured, modal plant, 15 deg): the hub rate then never stays within the
#: settling tolerance, so the shapers are designed on the first two flexible modes.
SHAPER_MODES = 2
#: Flexible modes the compared time-optimal profiles cancel: two are not enough, the
#: time-optimal profile of two modes leaves mode 3 (11 Hz) with a hub rate of 0.056 deg/s
#: (0.079 robust), above the settling tolerance; three modes cost 4e-4 t_rigid more.
TIME_OPTIMAL_MODES = 3
#: The tuned smooth law used when no settings file is given: the winner of
#: ``spaceslew tune`` with its defaults (15 deg, default spacecraft, modal plant, 1 kHz,
#: residual energy <= 1e-3 x bang-bang's; 128 Sobol points + 2 x 60 Nelder-Mead
#: evaluations, seed 0, 2.7 min on 2 cores). Measured: settle 4.553 s = 1.80 t_rigid,
#: residual 1.06e-5 J (bound 1.36e-5 J) on the modal plant; confirmed on MuJoCo
#: (N = 20): 4.552 s, 1.06e-5 J (bound 1.34e-5 J). A 4x larger search (256 points,
#: 4 x 80 evaluations) found 4.528 s: the plateau, not a better region. Rad units.
TUNED_SMOOTH_SETTINGS: Mapping[str, float | str] = {
    "T1": 0.3264,
    "alpha": 0.96569,
    "beta": 0.94327,
    "phi": 0.0642,
    "tanh_unit": "rad",
}
#: Compare's result file in ``--out DIR`` (beside one directory per law).
COMPARE_FILE = "compare.json"


@dataclass(frozen=True)
class Entry:
    """One compared law: a ``label`` (table row, output directory), the registered
    ``law`` and its ``settings``."""

    label: str
    law: str
    settings: Mapping[str, Any] = field(default_factory=dict)


def default_entries(tuned: Mapping[str, Any] | None = None) -> list[Entry]:
    """Bang-bang first (the energy reference), then the smooth laws and the baselines."""
    shaped = {"n_modes": SHAPER_MODES}
    return [
        Entry("bang-bang", "bang-bang"),
        Entry("smooth-fig3", "smooth", dict(FIG3_SETTINGS)),
        Entry("smooth-fig4", "smooth", dict(FIG4_SETTINGS)),
        Entry("smooth-tuned", "smooth", dict(TUNED_SMOOTH_SETTINGS if tuned is None else tuned)),
        Entry("lqr-modal", "lqr-modal"),
        Entry("zv", "zv", shaped),
        Entry("zvd", "zvd", shaped),
        Entry("time-optimal", "time-optimal", {"n_modes": TIME_OPTIMAL_MODES}),
        Entry("robust-time-optimal", "robust-time-optimal", {"n_modes": TIME_OPTIMAL_MODES}),
        Entry("tracked-time-optimal", "tracked-time-optimal"),
        Entry("adaptive-time-optimal", "adaptive-time-optimal"),
    ]


DEFAULT_ENTRIES = tuple(default_entries())


@dataclass(frozen=True)
class CompareRow:
    """One law's metrics, with the ratios to ``t_rigid`` and to bang-bang's energy."""

    entry: Entry
    metrics: Mapping[str, float | int | None]
    reference_energy: float | None  # J, bang-bang's residual elastic energy

    @property
    def settle_time_ratio(self) -> float | None:
        settle = self.metrics["settle_time"]
        return None if settle is None else float(settle) / float(self.metrics["t_rigid"])

    @property
    def residual_energy_ratio(self) -> float | None:
        energy, reference = self.metrics["residual_elastic_energy"], self.reference_energy
        if energy is None or not reference:
            return None
        return float(energy) / reference

    @property
    def meets_goal(self) -> bool | None:
        """Whether the row meets the goal; ``None`` when bang-bang, the energy reference,
        has not settled (with noisy sensors it can chatter to the end)."""
        if not self.reference_energy:
            return None
        ratio, energy = self.settle_time_ratio, self.residual_energy_ratio
        return (
            ratio is not None
            and energy is not None
            and ratio <= GOAL_SETTLE_RATIO
            and energy <= GOAL_ENERGY_RATIO
        )

    def as_dict(self) -> dict[str, Any]:
        """The JSON row: ``law`` (the entry's label), the registered law, its settings and
        the metrics."""
        m = self.metrics
        return {
            "law": self.entry.label,
            "registered_law": self.entry.law,
            "settings": dict(self.entry.settings),
            "t_rigid": m["t_rigid"],
            "settle_time": m["settle_time"],
            "settle_time_ratio": self.settle_time_ratio,
            "residual_elastic_energy": m["residual_elastic_energy"],
            "residual_energy_ratio": self.residual_energy_ratio,
            "peak_torque": m["peak_torque"],
            "torque_sign_changes": m["torque_sign_changes"],
            "final_elastic_energy": m["final_elastic_energy"],
            "final_error_deg": m["final_error_deg"],
            "meets_goal": self.meets_goal,
        }


# --- the comparison ------------------------------------------------------------------------


def scenarios_for(base: Scenario, entries: Iterable[Entry]) -> list[Scenario]:
    """``base`` with each entry's law and settings."""
    return [base.with_(law=e.law, settings=dict(e.settings)) for e in entries]


def check_entries(entries: Sequence[Entry]) -> None:
    labels = [e.label for e in entries]
    if not entries or entries[0].law != "bang-bang":
        raise ParameterError(
            f"the first entry must be bang-bang (the energy reference), got {labels[:1]}"
        )
    if len(set(labels)) != len(labels):
        raise ParameterError(f"entry labels must be unique, got {labels}")


def compare(
    base: Scenario,
    entries: Sequence[Entry] = DEFAULT_ENTRIES,
    workers: int | None = None,
    progress: bool = True,
) -> tuple[list[CompareRow], list[SlewResult]]:
    """Run every entry on ``base``'s spacecraft, slew and plant.

    Returns:
        The rows (in ``entries`` order) and the results of the runs.
    """
    check_entries(entries)
    results = run_parallel(
        scenarios_for(base, entries), simulate, workers, f"compare ({base.plant})", progress
    )
    reference = results[0].metrics()["residual_elastic_energy"]
    rows = [
        CompareRow(entry, result.metrics(), None if reference is None else float(reference))
        for entry, result in zip(entries, results, strict=True)
    ]
    return rows, results


def save_comparison(
    rows: Sequence[CompareRow], results: Sequence[SlewResult], out_dir: str | Path
) -> Path:
    """``DIR/<label>/`` (result.npz, summary.json) per run and ``DIR/compare.json``."""
    out = Path(out_dir)
    for row, result in zip(rows, results, strict=True):
        save_result(result, out / row.entry.label)
    return write_json([row.as_dict() for row in rows], out / COMPARE_FILE)


def write_json(document: Any, path: Path) -> Path:
    """Write ``document`` as JSON to ``path`` atomically (a temporary file, then rename)."""
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    with staged_file(path) as temporary:
        temporary.write_text(text, encoding="utf-8")
    return path


# --- the table -------------------------------------------------------------------------------

_COLUMNS = (
    ("law", "law", "{}"),
    ("settle_time", "settle (s)", "{:.3f}"),
    ("settle_time_ratio", "settle / t_rigid", "{:.2f}"),
    ("residual_elastic_energy", "residual E (J)", "{:.2e}"),
    ("residual_energy_ratio", "E / bang-bang's", "{:.1e}"),
    ("peak_torque", "peak |u| (N·m)", "{:.3f}"),
    ("torque_sign_changes", "sign changes", "{:d}"),
    ("meets_goal", "goal", "{}"),
)


def _cell(row: CompareRow, key: str, fmt: str) -> str:
    """``n/a`` where the energy reference is missing (bang-bang never settled)."""
    if key in ("residual_energy_ratio", "meets_goal") and not row.reference_energy:
        return "n/a"
    return format_metric(row.as_dict()[key], fmt)


def format_table(rows: Sequence[CompareRow]) -> str:
    """An aligned text table of the rows, with t_rigid and the goal underneath."""
    head = [title for _, title, _ in _COLUMNS]
    body = [[_cell(row, key, fmt) for key, _, fmt in _COLUMNS] for row in rows]
    lines = [text_table(head, body)]
    t_rigid = rows[0].metrics["t_rigid"] if rows else math.nan
    lines.append(
        f"t_rigid = {t_rigid:.3f} s (eq 10); goal: settle <= {GOAL_SETTLE_RATIO} t_rigid with "
        f"residual energy <= {GOAL_ENERGY_RATIO:g} x bang-bang's. Settled: {SETTLE_RULE}; "
        "residual energy: elastic energy at that time."
    )
    if rows and not rows[0].reference_energy:
        lines.append("n/a: bang-bang, the energy reference, has not settled by the run's end.")
    return "\n".join(lines)
