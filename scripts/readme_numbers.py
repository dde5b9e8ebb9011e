"""Every number the README and docs quote, re-measured with the command that measures it.

    python scripts/readme_numbers.py            # measure and print each quoted number
    python scripts/readme_numbers.py --check    # exit 1 where a quote is off by more
                                                # than its spread (or no longer found)
    python scripts/readme_numbers.py --check --fast   # the modal-plant part (CI: tests/)

Each :class:`Quote` finds its number in a file by a regular expression (group
``value``), and says how far the measurement may be from it: by default the quote's own
rounding (half a unit in its last digit: "1.87" holds 1.865 .. 1.875, "3,799" is exact).
Wall times depend on the machine's load: they are printed with the load average but
checked only with ``--timings`` (then within the stated spread).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Quote:
    """One quoted number: where (``path``, ``pattern`` with a ``value`` group), the
    ``command`` that measures it, how (``measure``), and its allowed ``spread`` (absolute,
    in the quote's unit; ``None``: the quote's rounding)."""

    name: str
    path: str
    pattern: str
    command: str
    measure: Callable[[], float]
    fast: bool = False
    spread: float | None = None
    timing: bool = False


def parse_number(text: str) -> tuple[float, float]:
    """(value, half a unit in its last digit) of a quoted number: ``3,801``, ``3.2e-4``,
    ``1.87``, ``−0.5`` (a minus sign)."""
    text = text.replace(",", "").replace("−", "-").strip()
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    half = 0.5 * 10.0 ** (-decimals) * 10.0 ** int(exponent or 0)
    return float(text), half


def find_quote(quote: Quote) -> str:
    """The number's text in its file; ParameterError-free: raises LookupError."""
    text = (ROOT / quote.path).read_text(encoding="utf-8")
    match = re.search(quote.pattern, text)
    if match is None:
        raise LookupError(f"{quote.path}: no longer quotes {quote.name} (/{quote.pattern}/)")
    return match.group("value")


# --- the measurements (each run once, then shared) --------------------------------------


@functools.cache
def _metrics(plant: str, label: str) -> dict:
    """The metrics of ``spaceslew compare``'s row ``label`` on ``plant`` (its scenario)."""
    from spaceslew.sim.scenario import rest_to_rest
    from spaceslew.sim.simulate import run
    from spaceslew.studies.compare import default_entries

    entry = {e.label: e for e in default_entries()}[label]
    base = rest_to_rest(15.0, plant=plant)
    return run(base.with_(law=entry.law, settings=dict(entry.settings))).metrics()


def compare_row(plant: str, label: str) -> dict:
    """``spaceslew compare --plant PLANT --json``'s row ``label`` (bang-bang's energy the
    reference), running only that row and bang-bang."""
    from spaceslew.studies.compare import CompareRow, default_entries

    entry = {e.label: e for e in default_entries()}[label]
    reference = _metrics(plant, "bang-bang")["residual_elastic_energy"]
    return CompareRow(entry, _metrics(plant, label), reference).as_dict()


def row(plant: str, label: str, key: str) -> Callable[[], float]:
    return lambda: float(compare_row(plant, label)[key])


def energy_gap_pct(label: str) -> Callable[[], float]:
    """% by which the modal plant's residual energy is below MuJoCo's."""

    def measure() -> float:
        modal = compare_row("modal", label)["residual_elastic_energy"]
        mujoco = compare_row("mujoco", label)["residual_elastic_energy"]
        return 100.0 * (1.0 - modal / mujoco)

    return measure


def max_energy_gap_pct(skip: tuple[str, ...]) -> Callable[[], float]:
    """The largest |modal / MuJoCo - 1| of the residual energies, in %, over the README
    table's rows but ``skip``."""
    labels = ("bang-bang", "smooth-fig3", "smooth-fig4", "smooth-tuned", "lqr-modal", "zvd")

    def measure() -> float:
        gaps = [
            abs(
                compare_row("modal", k)["residual_elastic_energy"]
                / compare_row("mujoco", k)["residual_elastic_energy"]
                - 1.0
            )
            for k in labels
            if k not in skip
        ]
        return 100.0 * max(gaps)

    return measure


@functools.cache
def rigid_profile_energy() -> float:
    """J, the rigid bang-bang profile's residual energy on the modal plant (limits' E_rigid:
    at the end of the run, as it never settles)."""
    from spaceslew.sim.scenario import rest_to_rest
    from spaceslew.sim.simulate import run
    from spaceslew.studies.limits import residual_energy

    scenario = rest_to_rest(15.0, plant="modal", law="time-optimal", settings={"n_modes": 0})
    return residual_energy(run(scenario).metrics())


def over_rigid_profile(label: str) -> Callable[[], float]:
    """``label``'s residual energy on the modal plant over :func:`rigid_profile_energy`."""
    return lambda: compare_row("modal", label)["residual_elastic_energy"] / rigid_profile_energy()


def total_inertia() -> float:
    from spaceslew.params import DEFAULT_SPACECRAFT

    return DEFAULT_SPACECRAFT.total_inertia


def first_mode_hz() -> float:
    from spaceslew.params import DEFAULT_SPACECRAFT
    from spaceslew.reference.modal import build_modal_model

    return float(build_modal_model(DEFAULT_SPACECRAFT).frequencies_hz[1])


def fig6_static_energy() -> float:
    """J, E = 1/2 sum (V'_i I theta''_target / omega_i)^2 on the default spacecraft."""
    from spaceslew.params import DEFAULT_SPACECRAFT
    from spaceslew.reference.modal import build_modal_model

    torque = DEFAULT_SPACECRAFT.total_inertia * math.radians(5.0)
    return build_modal_model(DEFAULT_SPACECRAFT).static_elastic_energy(torque)


@functools.cache
def fig6_energy(plant: str) -> tuple:
    """(t s, elastic energy J) of the Fig 6 run on ``plant``."""
    from spaceslew.sim.scenario import fig6_tracking
    from spaceslew.sim.simulate import run

    result = run(fig6_tracking(plant=plant))
    return result.t, result.elastic_energy


def fig6_energy_at(t_s: float) -> Callable[[], float]:
    """J, the rotating reference's elastic energy at ``t_s`` in the Fig 6 run."""

    def measure() -> float:
        import numpy as np

        t, energy = fig6_energy("modal-rotating")
        return float(energy[int(np.searchsorted(t, t_s))])

    return measure


def wall_s(command: list[str]) -> Callable[[], float]:
    """s of wall time of ``spaceslew COMMAND`` in a fresh process."""

    def measure() -> float:
        import subprocess

        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "spaceslew", *command], check=True,
                       capture_output=True, cwd=ROOT)  # fmt: skip
        return time.perf_counter() - start

    return measure


def campaign_wall_s() -> float:
    """s, the runs of a fresh 1,000-run modal campaign of the smooth law
    (examples/campaign.toml): campaign.json's ``wall_time_s``."""
    import json
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        command = ["campaign", "examples/campaign.toml", "--law", "smooth", "--quiet"]
        out = f"{scratch}/campaign"
        subprocess.run([sys.executable, "-m", "spaceslew", *command, "--out", out],
                       check=True, capture_output=True, cwd=ROOT)  # fmt: skip
        return float(json.loads(Path(out, "campaign.json").read_text())["wall_time_s"])


def _table(label: str, column: int) -> str:
    """The pattern of README's compare table cell ``column`` (1-based) of row ``label``."""
    cells = r"\s*[^|]*\|" * (column - 1)
    return rf"\| {re.escape(label)} \|{cells}\s*(?P<value>[-−0-9.,e]+)"


COMPARE = "spaceslew compare --json (MuJoCo, 15 deg, default spacecraft)"
COMPARE_MODAL = "spaceslew compare --plant modal --json"
#: Sign changes of the bang-bang law's chatter: after the arrival it switches on a
#: function that is zero to rounding, so the count follows the BLAS kernel and threads
#: (3,799 on Haswell with 2 threads, 3,855 on Sandybridge with 1, 3,847 on another stack).
CHATTER_SPREAD = 60.0
FIG6 = "spaceslew slew --plant modal-rotating (Fig 6: -57.3 deg, 2 deg/s, 5 deg/s^2, 40 s)"
README = "README.md"
#: The README's compare table: (row label, compare label).
TABLE_ROWS = (
    ("bang-bang", "bang-bang"),
    ("smooth, Fig 3 settings", "smooth-fig3"),
    ("smooth, Fig 4 settings", "smooth-fig4"),
    ("smooth, tuned (`spaceslew tune`)", "smooth-tuned"),
    ("LQR, terminal constraint", "lqr-modal"),
    ("ZV-shaped bang-bang (2 modes)", "zv"),
    ("ZVD-shaped bang-bang (2 modes)", "zvd"),
    ("time-optimal (3 modes)", "time-optimal"),
    ("robust time-optimal (3 modes)", "robust-time-optimal"),
    ("tracked time-optimal", "tracked-time-optimal"),
)
#: Its columns: (column, compare key, what).
TABLE_COLUMNS = (
    (1, "settle_time_ratio", "settle / t_rigid"),
    (2, "residual_energy_ratio", "residual energy / bang-bang's"),
    (4, "torque_sign_changes", "torque sign changes"),
)

QUOTES: list[Quote] = [
    Quote("total inertia (kg·m²)", README, r"total inertia (?P<value>[0-9.]+) kg·m²",
          "spaceslew modes", total_inertia, fast=True),
    Quote("first flexible mode (Hz)", README, r"first antisymmetric mode (?P<value>[0-9.]+) Hz",
          "spaceslew modes", first_mode_hz, fast=True),
    Quote("t_rigid (s)", README, r"t_rigid =\s+(?P<value>[0-9.]+) s, ",
          COMPARE_MODAL, row("modal", "bang-bang", "t_rigid"), fast=True),
    Quote("bang-bang sign changes, modal", README,
          r"(?P<value>[0-9,]+)\s+sign changes of bang-bang's torque on the modal plant",
          COMPARE_MODAL,
          row("modal", "bang-bang", "torque_sign_changes"), fast=True,
          spread=CHATTER_SPREAD),
    Quote("bang-bang sign changes (laws table)", README,
          r"chatters between ±u0 \((?P<value>[0-9,]+) sign changes", COMPARE,
          row("mujoco", "bang-bang", "torque_sign_changes"), spread=CHATTER_SPREAD),
    Quote("ZV energy on modal below MuJoCo's (%)", README,
          r"except ZV's, (?P<value>[0-9]+) % lower", f"{COMPARE} and {COMPARE_MODAL}",
          energy_gap_pct("zv"), spread=1.0),
    Quote("other energies modal vs MuJoCo (%)", README,
          r"residual energies within (?P<value>[0-9.]+) %", f"{COMPARE} and {COMPARE_MODAL}",
          max_energy_gap_pct(skip=("zv",)), spread=0.5),
    Quote("tracked time-optimal settle, modal (t_rigid)", README,
          r"settles at \*\*(?P<value>[0-9.]+) t_rigid\*\*", COMPARE_MODAL,
          row("modal", "tracked-time-optimal", "settle_time_ratio"), fast=True),
    Quote("tracked time-optimal energy ratio, modal", README,
          r"t_rigid\*\* with \*\*(?P<value>[0-9.e-]+)\*\*", f"{COMPARE_MODAL}; limits' E_rigid",
          over_rigid_profile("tracked-time-optimal"), fast=True),
    Quote("Fig 6 static elastic energy (J)", "docs/reproducing.md",
          r"/ ωᵢ\)² = (?P<value>[0-9.e-]+) J", "ModalModel.static_elastic_energy",
          fig6_static_energy, fast=True),
    Quote("Fig 6 energy at 15 s, rotating (J)", "docs/reproducing.md",
          r"falls from (?P<value>[0-9.e-]+) J at 15 s", FIG6, fig6_energy_at(15.0), fast=True),
    Quote("Fig 6 energy at 40 s, rotating (J)", "docs/reproducing.md",
          r"J at 15 s to (?P<value>[0-9.e-]+) J", FIG6, fig6_energy_at(39.9), fast=True),
    *(
        Quote(f"compare table: {label}, {what}", README, _table(text, column), COMPARE,
              row("mujoco", label, key))
        for text, label in TABLE_ROWS
        for column, key, what in TABLE_COLUMNS
    ),
    Quote("robustness --grid wall time (min)", README,
          r"modal plant, (?P<value>[0-9.]+) min measured under a\s+load",
          "spaceslew robustness --grid --quiet",
          lambda: wall_s(["robustness", "--grid", "--quiet"])() / 60.0, spread=3.0, timing=True),
    Quote("robustness wall time (min)", README, r"seed 0; (?P<value>[0-9.]+) min under the",
          "spaceslew robustness --quiet",
          lambda: wall_s(["robustness", "--quiet"])() / 60.0, spread=2.0, timing=True),
    Quote("1,000-run modal campaign (s)", README,
          r"campaign of the 15° smooth slew in (?P<value>[0-9.]+)–[0-9.]+ s",
          "spaceslew campaign examples/campaign.toml --law smooth --samples 1000 --quiet",
          campaign_wall_s,
          spread=10.0, timing=True),
]  # fmt: skip


def check(quote: Quote, timings: bool) -> tuple[str, bool]:
    """One line for ``quote`` and whether it holds."""
    try:
        text = find_quote(quote)
    except LookupError as exc:
        return f"MISSING {exc}", False
    quoted, rounding = parse_number(text)
    spread = rounding if quote.spread is None else quote.spread
    measured = quote.measure()
    ok = abs(measured - quoted) <= spread * (1.0 + 1e-9)
    held = ok or (quote.timing and not timings)
    verdict = "ok" if ok else ("off (timing, not checked)" if held else "OFF")
    line = (
        f"{verdict:>4}  {quote.name}: quoted {text} (± {spread:.3g}), measured {measured:.6g}"
        f"  [{quote.path}; {quote.command}]"
    )
    return line, held


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a quote is off")
    parser.add_argument("--fast", action="store_true", help="only the fast (modal) quotes")
    parser.add_argument("--timings", action="store_true", help="check wall times too")
    args = parser.parse_args(argv)
    quotes = [q for q in QUOTES if q.fast or not args.fast]
    quotes = [q for q in quotes if not q.timing or args.timings or not args.check]
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    failed = 0
    for quote in quotes:
        line, held = check(quote, args.timings)
        failed += not held
        print(line, flush=True)
    if args.check and failed:
        print(f"{failed} quoted number(s) off", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
