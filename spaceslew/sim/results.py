"""One result type for every run: :class:`SlewResult`, its metrics, and its files.

A result holds the sampled time series of a closed-loop slew (one sample per control
step, the first at t = 0 before any torque), the generalised coordinates needed to redraw
the structure later (MuJoCo ``qpos`` or modal ``eta``), and the metadata of the run.
It is saved as ``result.npz`` (the array names below are its keys) plus
``summary.json`` (metadata and metrics) in one directory; :func:`load_result` gives the
same object back. Plots, replays and the cross-validation read results; they never
re-run a simulation.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spaceslew.errors import ParameterError
from spaceslew.io.atomic import staged_file
from spaceslew.io.run_dir import check_manifest

#: Time series every result carries, all of shape (n_samples,), SI units.
SERIES = (
    "t",  # s
    "hub_angle",  # rad
    "hub_rate",  # rad/s
    "error",  # rad, e = theta - theta_target
    "error_rate",  # rad/s
    "target_angle",  # rad
    "torque",  # N*m, applied during [t_k, t_k+1) (zero-order hold; through the actuator,
    # :mod:`spaceslew.sim.actuator`); the last sample's is what the actuator would apply
    # next for the law's next command (computed, not simulated)
    "elastic_energy",  # J
    "tip_deflection",  # m, appendage 0's tip, elastic part in the hub frame
    "torque_command",  # N*m, the law's command at t_k (equal to torque when ideal)
    "wheel_speed",  # rad/s, the reaction wheel relative to the hub at t_k
    "measured_angle",  # rad, the hub angle the law saw (sensors: spaceslew.sim.sensors)
    "measured_rate",  # rad/s, the hub rate the law saw
    "estimated_angle",  # rad, the hub angle of the law's estimator
    # (:mod:`spaceslew.control.estimator`); of a law without one, what it read (measured_angle)
    "estimated_rate",  # rad/s, the hub rate of the law's estimator (or measured_rate)
)


def series_sample(
    t: float, hub: tuple[Any, Any], target: tuple[Any, Any], command: Any, applied: Any,
    energy: Any, tip: Any, wheel_speed: Any, measured: tuple[Any, Any],
    estimate: tuple[Any, Any],
) -> dict[str, Any]:  # fmt: skip
    """Every :data:`SERIES` at one sample ``t`` (s), floats for one run or ``(nsim,)``
    arrays for a batch: the true ``hub`` and the ``target`` (angle rad, rate rad/s), the
    law's ``command`` and the ``applied`` torque (N*m), the elastic ``energy`` (J), the
    ``tip`` deflection (m), the ``wheel_speed`` (rad/s), what the law ``measured`` and its
    ``estimate`` of the hub (rad, rad/s). The one place a sample is assembled, for the
    single-run and the batch loops alike."""
    (angle, rate), (target_angle, target_rate) = hub, target
    return {
        "t": t, "hub_angle": angle, "hub_rate": rate, "error": angle - target_angle,
        "error_rate": rate - target_rate, "target_angle": target_angle, "torque": applied,
        "elastic_energy": energy, "tip_deflection": tip, "torque_command": command,
        "wheel_speed": wheel_speed, "measured_angle": measured[0],
        "measured_rate": measured[1], "estimated_angle": estimate[0],
        "estimated_rate": estimate[1],
    }  # fmt: skip


#: The series a result file without an actuator model lacks (:func:`load_result`
#: rebuilds them: its actuator was ideal and its wheel started at rest on the hub).
ACTUATOR_SERIES = ("torque_command", "wheel_speed")
#: Series a result file without a sensor model lacks, and what stands for each: its
#: sensors were ideal, so the law saw the true hub state.
_MEASURED_BEFORE_SENSORS = {"measured_angle": "hub_angle", "measured_rate": "hub_rate"}
#: Series a result file without an estimator lacks: its law read the sensors.
_ESTIMATED_BEFORE_ESTIMATOR = {
    "estimated_angle": "measured_angle",
    "estimated_rate": "measured_rate",
}
#: Names of the generalised-coordinate array, by plant: shape (n_samples, n_coords).
COORDINATE_NAMES = ("qpos", "eta")

#: Settling tolerances of the ``settle_time`` metric, in degrees and deg/s.
SETTLE_ANGLE_TOL_DEG = 0.05
SETTLE_RATE_TOL_DEG_S = 0.05
#: A torque sign change counts only between samples with |u| >= this fraction of u0,
#: so the fine-pointing phase's tiny corrections are not counted as control switches.
SIGN_CHANGE_FRACTION = 0.01

RESULT_FILE = "result.npz"
SUMMARY_FILE = "summary.json"


@dataclass
class SlewResult:
    """The sampled history of one closed-loop slew, with its metadata.

    Attributes:
        series: the arrays named in :data:`SERIES`.
        coordinate_name: ``"qpos"`` (MuJoCo) or ``"eta"`` (modal plant).
        coordinates: (n_samples, n_coords) generalised coordinates.
        metadata: JSON-serialisable facts of the run: ``plant``, ``law``,
            ``controller_settings``, ``spacecraft`` (parameter table), ``n_segments``,
            ``timestep``, ``control_dt``, ``duration``, ``target``, ``initial``,
            ``versions``, ``max_torque``, ``total_inertia``.
    """

    series: dict[str, np.ndarray]
    coordinate_name: str
    coordinates: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [name for name in SERIES if name not in self.series]
        if missing:
            raise ParameterError(f"SlewResult is missing series {missing}")
        if self.coordinate_name not in COORDINATE_NAMES:
            raise ParameterError(
                f"coordinate_name must be one of {COORDINATE_NAMES}, got {self.coordinate_name!r}"
            )
        n = len(self.series["t"])
        bad = {k: len(v) for k, v in self.series.items() if len(v) != n}
        if bad or len(self.coordinates) != n:
            raise ParameterError(f"series lengths differ from len(t) = {n}: {bad}")

    @property
    def t(self) -> np.ndarray:
        """s, sample times (one per control step, the first at 0 before any torque)."""
        return self.series["t"]

    @property
    def hub_angle(self) -> np.ndarray:
        """rad, the hub's true attitude."""
        return self.series["hub_angle"]

    @property
    def hub_rate(self) -> np.ndarray:
        """rad/s, the hub's true rate."""
        return self.series["hub_rate"]

    @property
    def measured_angle(self) -> np.ndarray:
        """rad, the hub angle the law saw (the true one with ideal sensors)."""
        return self.series["measured_angle"]

    @property
    def measured_rate(self) -> np.ndarray:
        """rad/s, the hub rate the law saw."""
        return self.series["measured_rate"]

    @property
    def error(self) -> np.ndarray:
        """rad, e = theta - theta_target."""
        return self.series["error"]

    @property
    def error_rate(self) -> np.ndarray:
        """rad/s, e_dot."""
        return self.series["error_rate"]

    @property
    def target_angle(self) -> np.ndarray:
        """rad, the target's attitude."""
        return self.series["target_angle"]

    @property
    def torque(self) -> np.ndarray:
        """N*m, held over [t_k, t_k+1); the last sample's is the next command (not simulated)."""
        return self.series["torque"]

    @property
    def torque_command(self) -> np.ndarray:
        """N*m, the law's command at each sample (before the actuator)."""
        return self.series["torque_command"]

    @property
    def wheel_speed(self) -> np.ndarray:
        """rad/s, the reaction wheel's speed relative to the hub."""
        return self.series["wheel_speed"]

    @property
    def elastic_energy(self) -> np.ndarray:
        """J, the structure's elastic energy."""
        return self.series["elastic_energy"]

    @property
    def tip_deflection(self) -> np.ndarray:
        """m, appendage 0's elastic tip deflection in the hub frame."""
        return self.series["tip_deflection"]

    def metrics(
        self,
        angle_tol_deg: float = SETTLE_ANGLE_TOL_DEG,
        rate_tol_deg_s: float = SETTLE_RATE_TOL_DEG_S,
    ) -> dict[str, float | int | None]:
        """The run's metrics, SI units unless the name says ``_deg``."""
        return compute_metrics(self, angle_tol_deg, rate_tol_deg_s)

    def summary(self) -> dict[str, Any]:
        """Metrics plus the identifying metadata: what ``summary.json`` holds."""
        meta = self.metadata
        head = {key: meta.get(key) for key in ("plant", "law", "n_segments", "duration")}
        return {**head, **self.metrics(), "metadata": meta}


#: The settling rule in words, for reports and tables.
SETTLE_RULE = (
    f"|e| <= {SETTLE_ANGLE_TOL_DEG:g} deg and |e_dot| <= {SETTLE_RATE_TOL_DEG_S:g} deg/s "
    "from then on to the end of the run"
)


def format_metric(value: Any, fmt: str) -> str:
    """A metric for a table: ``never`` for an unsettled run (None or inf), yes/no for a
    flag, else ``fmt.format(value)``."""
    if value is None or (isinstance(value, float) and math.isinf(value)):
        return "never"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return fmt.format(value)


def settle_index(result: SlewResult, angle_tol_deg: float, rate_tol_deg_s: float) -> int | None:
    """Index of the first sample after which |e| and |e_dot| stay within tolerance to the
    end of the run, or None if the last sample is outside it."""
    inside = (np.abs(np.degrees(result.series["error"])) <= angle_tol_deg) & (
        np.abs(np.degrees(result.series["error_rate"])) <= rate_tol_deg_s
    )
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 0 if outside.size == 0 else int(outside[-1]) + 1


def torque_sign_changes(torque: np.ndarray, max_torque: float) -> int:
    """Sign changes of the torque history among samples with |u| >= 1 % of u0."""
    significant = torque[np.abs(torque) >= SIGN_CHANGE_FRACTION * max_torque]
    return int(np.count_nonzero(np.diff(np.sign(significant)) != 0))


def rigid_time(result: SlewResult) -> float:
    """s, the rigid-body minimum time of eq (9)/(10) with the total inertia, from the
    run's initial error state (for an accelerating target, with the asymmetric bounds
    the plain formula does not cover: the symmetric formula is reported)."""
    from spaceslew.control.rigid import minimum_time

    meta = result.metadata
    return minimum_time(
        float(result.series["error"][0]),
        float(result.series["error_rate"][0]),
        float(meta["total_inertia"]),
        float(meta["max_torque"]),
    )


def compute_metrics(
    result: SlewResult, angle_tol_deg: float, rate_tol_deg_s: float
) -> dict[str, float | int | None]:
    s = result.series
    settle = settle_index(result, angle_tol_deg, rate_tol_deg_s)
    energy = s["elastic_energy"]
    return {
        "t_rigid": rigid_time(result),
        "settle_time": None if settle is None else float(s["t"][settle]),
        "residual_elastic_energy": None if settle is None else float(energy[settle]),
        "final_elastic_energy": float(energy[-1]),
        "max_elastic_energy": float(np.max(energy)),
        "peak_torque": float(np.max(np.abs(s["torque"]))),
        "final_error_deg": float(np.degrees(s["error"][-1])),
        "torque_sign_changes": torque_sign_changes(
            s["torque"], float(result.metadata["max_torque"])
        ),
    }


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-serialisable: {value!r}")


def _dumps(document: Any) -> str:
    return json.dumps(document, indent=2, default=_json_default, allow_nan=False)


def save_result(result: SlewResult, directory: str | Path) -> Path:
    """Write ``result.npz`` and ``summary.json`` into ``directory`` (created if needed).

    Both files are first written completely to temporary names in the same directory,
    then renamed (:mod:`spaceslew.io.atomic`): a failed save leaves no result behind.
    """
    directory = Path(directory)
    arrays = {**result.series, result.coordinate_name: result.coordinates}
    arrays["metadata_json"] = np.array(_dumps(result.metadata))
    summary_text = _dumps(result.summary())
    with staged_file(directory / RESULT_FILE) as npz, staged_file(directory / SUMMARY_FILE) as js:
        np.savez_compressed(npz, allow_pickle=False, **arrays)
        js.write_text(summary_text, encoding="utf-8")
    return directory


def load_result(path: str | Path) -> SlewResult:
    """Read a result from its directory or its ``.npz`` file."""
    path = Path(path)
    npz = path / RESULT_FILE if path.is_dir() else path
    if not npz.is_file():
        raise ParameterError(
            f"no saved result at {str(path)!r} (expected a directory with "
            f"{RESULT_FILE} or an .npz file)"
        )
    check_manifest(npz.parent, npz.name)
    arrays = _read_arrays(npz)
    try:
        metadata = json.loads(str(arrays.pop("metadata_json")))
    except KeyError:
        raise ParameterError(f"{str(npz)!r} is not a spaceslew result (no metadata)") from None
    except json.JSONDecodeError as exc:
        raise ParameterError(f"{str(npz)!r} has unreadable metadata: {exc}") from None
    coordinate_name = next((n for n in COORDINATE_NAMES if n in arrays), None)
    if coordinate_name is None:
        raise ParameterError(f"{str(npz)!r} holds no generalised coordinates {COORDINATE_NAMES}")
    coordinates = arrays.pop(coordinate_name)
    for name, truth in (_MEASURED_BEFORE_SENSORS | _ESTIMATED_BEFORE_ESTIMATOR).items():
        if name not in arrays and truth in arrays:
            arrays[name] = arrays[truth]
    _check_finite(npz, {**arrays, coordinate_name: coordinates})
    if not any(name in arrays for name in ACTUATOR_SERIES):
        arrays |= _ideal_actuator_series(npz, arrays, metadata)
    return SlewResult(arrays, coordinate_name, coordinates, metadata)


def _ideal_actuator_series(
    npz: Path, arrays: dict[str, np.ndarray], metadata: dict[str, Any]
) -> dict[str, np.ndarray]:
    """:data:`ACTUATOR_SERIES` of a spacecraft result file that lacks them: the
    actuator was ideal (command = torque) and the wheel, of spin inertia
    ``WHEEL_INERTIA_RATIO * hub_inertia``, started at rest relative to the hub, so its
    absolute rate fell by ``torque * dt / J_w`` each period (exact for both plants)."""
    from spaceslew.params import WHEEL_INERTIA_RATIO

    hub_inertia = metadata.get("spacecraft", {}).get("hub_inertia")
    needed = {"t", "torque", "hub_rate"}
    if metadata.get("system") == "r2p2" or hub_inertia is None or not needed <= set(arrays):
        raise ParameterError(
            f"{str(npz)!r} lacks the series {list(ACTUATOR_SERIES)} (saved by an older "
            "spaceslew); run it again"
        )
    t, torque, rate = arrays["t"], arrays["torque"], arrays["hub_rate"]
    impulse = np.concatenate(([0.0], np.cumsum(torque[:-1] * np.diff(t))))
    absolute = rate[0] - impulse / (WHEEL_INERTIA_RATIO * float(hub_inertia))
    return {"torque_command": torque.copy(), "wheel_speed": absolute - rate}


def _read_arrays(npz: Path) -> dict[str, np.ndarray]:
    """Every array of ``npz``, or a ParameterError saying why it is not a result file."""
    try:
        with np.load(npz, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("a single array, not an .npz archive")
            return {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        reason = "not an .npz archive" if "pickled" in str(exc) else str(exc)
        raise ParameterError(
            f"cannot read result {str(npz)!r}: {reason} (truncated, or not a spaceslew result)"
        ) from None


def _check_finite(npz: Path, arrays: dict[str, np.ndarray]) -> None:
    """A result holds finite samples only; NaN or inf means a corrupted or foreign file."""
    for name, values in arrays.items():
        if values.dtype.kind == "f" and not np.isfinite(values).all():
            count = int(values.size - np.isfinite(values).sum())
            raise ParameterError(
                f"{str(npz)!r}: series {name!r} holds {count} non-finite value(s); "
                "a spaceslew result holds only finite samples"
            )
