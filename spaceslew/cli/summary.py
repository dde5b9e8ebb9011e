"""The text summary of one run (``spaceslew slew`` and ``spaceslew r2p2``): every metric
with its unit, in one table (:func:`spaceslew.io.table.format_table`).

The quantity column uses the key of ``summary.json`` (and of ``--json``), so a reader can
match the two; a run that never settled shows ``never`` for its settle time and
residual energy (:func:`spaceslew.sim.results.format_metric`), as every table does.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from spaceslew.io.table import format_table

#: Unit of every metric a single-body or two-body summary holds ("" for a count or a ratio).
METRIC_UNITS: Mapping[str, str] = {
    "duration": "s",
    "t_rigid": "s",
    "settle_time": "s",
    "residual_elastic_energy": "J",
    "final_elastic_energy": "J",
    "max_elastic_energy": "J",
    "peak_torque": "N·m",
    "final_error_deg": "deg",
    "torque_sign_changes": "",
    "max_abs_phi_deg": "deg",
    "max_abs_Y": "m",
    "max_abs_theta_A_deg": "deg",
    "peak_U_A": "N·m",
    "peak_U_B": "N·m",
    "peak_F_y": "N",
    "limit_U_A": "N·m",
    "limit_U_B": "N·m",
    "limit_F_y": "N",
    "max_limit_fraction": "",
}
#: Summary keys shown in the heading line instead of the table.
HEADING_KEYS = ("plant", "law", "n_segments")


def summary_table(summary: Mapping[str, Any], metadata: Mapping[str, Any]) -> str:
    """A heading (law, plant, discretisation) and the metrics table of one run."""
    from spaceslew.sim.results import format_metric

    rows = [
        [key, format_metric(value, _format_of(value)), _unit(key, value)]
        for key, value in summary.items()
        if key not in HEADING_KEYS
    ]
    table = format_table(["quantity", "value", "unit"], rows, left=1)
    return heading(summary, metadata) + "\n" + table


def _unit(key: str, value: Any) -> str:
    """``key``'s unit, or none beside ``never`` (an unsettled run has no settle time and no
    residual energy: "never J" would read as a quantity)."""
    return "" if value is None else METRIC_UNITS.get(key, "")


def _format_of(value: Any) -> str:
    if isinstance(value, int):
        return "{:d}"
    return "{:.6g}" if isinstance(value, float) else "{}"


def heading(summary: Mapping[str, Any], metadata: Mapping[str, Any]) -> str:
    """``law smooth on the mujoco plant (20 segments per appendage, control period 1 ms)``."""
    plant, law = summary.get("plant"), summary.get("law")
    details = []
    if summary.get("n_segments") is not None:
        details.append(f"{summary['n_segments']} segments per appendage")
    if metadata.get("control_dt") is not None:
        details.append(f"control period {1e3 * float(metadata['control_dt']):g} ms")
    scenario = f", {metadata['scenario']} scenario" if metadata.get("scenario") else ""
    line = f"law {law} on the {plant} plant{scenario} ({', '.join(details)})"
    hardware = metadata.get("hardware")
    if hardware is None:
        return line
    from spaceslew.params.hardware import describe_hardware

    described = describe_hardware(hardware)
    return line if described == "ideal" else f"{line}\nhardware: {described}"
