"""Golden outputs on any machine: exact digests on the numerical stack that made them,
stored arrays within a stated tolerance everywhere else.

Bit-identity is a property of the whole numerical stack: the package versions, the BLAS
library and the kernel its DYNAMIC_ARCH build picks for the CPU (``OPENBLAS_CORETYPE``
overrides it), the BLAS thread count, numpy's SIMD dispatch target and the C library's
maths. :func:`current_stack` records all of them; a golden file holds the digests of each
stack they were made on and, for every other stack, the runs' arrays (every
:data:`STRIDE`-th sample and the last, in an ``.npz`` beside it).

The tolerance, per series: ``|x - x_ref| <= RTOL * max|x_ref| + ATOL``. Another kernel
changes the last bits of the modal model (eigenvectors, ~n eps ~ 1e-15 relative) and of
every BLAS product; over these closed-loop runs that grows to at most 2e-11 of a series'
peak (measured: OpenBLAS Haswell, Sandybridge and Nehalem kernels, 1 and 2 threads;
1.2e-10 under the SSE-only Prescott kernel). RTOL = 1e-9 leaves a factor 50 (8). A change
of a law's gain by ``delta`` (relative) moves the smooth law's torque by ``1.36 delta`` of
its peak, so ``delta >= 1e-9`` is caught (tests/test_golden_outputs.py shows 2e-9); one
ulp (1.1e-16) is below any cross-kernel agreement and is caught by the digests alone.
ATOL = 1e-14 (SI units) is the rounding floor of series that are zero in exact
arithmetic (the synchronised R2P2 slew's phi and lateral_y, ~4e-16).
"""

from __future__ import annotations

import hashlib
import math
import platform
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_info

GOLDEN_DIR = Path(__file__).parent / "golden"
#: The stored arrays keep every STRIDE-th sample (and the last) of a time series: the
#: dynamics carry any change of one step into every later sample. Arrays of at most
#: WHOLE samples (per-run metrics of a batch) are kept whole.
STRIDE = 10
WHOLE = 100
#: Relative to a series' peak, and absolute (SI) floor; see the module docstring.
RTOL = 1e-9
ATOL = 1e-14
#: Distributions whose versions are part of the stack.
PACKAGES = ("numpy", "scipy", "mujoco")


def digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _numpy_simd() -> list[str]:
    from numpy._core import _multiarray_umath as umath

    return [target for target in umath.__cpu_dispatch__ if umath.__cpu_features__.get(target)]


def current_stack(blas_threads: int | None = None) -> dict[str, Any]:
    """The numerical stack of this process: versions, BLAS libraries (API, kernel,
    version), the BLAS thread count (``blas_threads`` when the runs set it themselves),
    numpy's SIMD dispatch targets and the C library."""
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS so that it is listed)

    blas = [lib for lib in threadpool_info() if lib["user_api"] == "blas"]
    threads = blas_threads if blas_threads is not None else max(lib["num_threads"] for lib in blas)
    return {
        "versions": {name: metadata.version(name) for name in PACKAGES},
        "blas": sorted(
            f"{lib['prefix']} {lib['internal_api']} {lib['version']} {lib['architecture']}"
            for lib in blas
        ),
        "blas_threads": threads,
        "numpy_simd": _numpy_simd(),
        "libc": " ".join(platform.libc_ver()),
        "machine": platform.machine(),
    }


def stack_difference(recorded: Mapping[str, Any], current: Mapping[str, Any]) -> list[str]:
    """The fields of ``recorded`` that differ from ``current`` (all of ``recorded``'s
    fields must be present: a stack recorded in part never matches)."""
    return [key for key in current if recorded.get(key) != current[key]]


def digests_for(golden: Mapping[str, Any], current: Mapping[str, Any]) -> dict | None:
    """The digests made on ``current``'s stack, or None when none were."""
    for entry in golden["digests"]:
        if not stack_difference(entry["stack"], current):
            return entry["runs"]
    return None


def subsample(array: np.ndarray) -> np.ndarray:
    """Every STRIDE-th sample along the first axis, and the last (short arrays whole)."""
    if len(array) <= WHOLE:
        return np.asarray(array)
    index = np.unique(np.r_[np.arange(0, len(array), STRIDE), len(array) - 1])
    return np.asarray(array)[index]


def stored_arrays(name: str) -> dict[str, dict[str, np.ndarray]]:
    """``run -> series -> array`` from ``tests/golden/<name>.npz`` (keys ``run:series``)."""
    runs: dict[str, dict[str, np.ndarray]] = {}
    with np.load(GOLDEN_DIR / f"{name}.npz") as data:
        for key in data.files:
            run, series = key.split(":")
            runs.setdefault(run, {})[series] = data[key]
    return runs


def save_arrays(name: str, runs: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    flat = {
        f"{run}:{series}": array
        for run, arrays in runs.items()
        for series, array in arrays.items()
    }
    np.savez_compressed(GOLDEN_DIR / f"{name}.npz", **flat)


def worst_deviation(got: np.ndarray, stored: np.ndarray) -> float:
    """``max |x - x_ref| / (RTOL * max|x_ref| + ATOL)``: at most 1 within tolerance; NaNs
    must sit where the stored ones do."""
    got, stored = np.asarray(got, dtype=float), np.asarray(stored, dtype=float)
    if got.shape != stored.shape:
        return math.inf
    nan = np.isnan(stored)
    if not np.array_equal(nan, np.isnan(got)):
        return math.inf
    if nan.all():
        return 0.0
    scale = RTOL * float(np.max(np.abs(stored[~nan]))) + ATOL
    return float(np.max(np.abs(got[~nan] - stored[~nan]))) / scale


def deviations(
    got: Mapping[str, np.ndarray], stored: Mapping[str, np.ndarray]
) -> dict[str, float]:
    """Per stored series, :func:`worst_deviation` of the run's series (subsampled, cut to
    the stored length)."""
    return {
        series: worst_deviation(subsample(np.asarray(got[series]))[: len(ref)], ref)
        for series, ref in stored.items()
    }


def assert_within_tolerance(
    got: Mapping[str, np.ndarray], stored: Mapping[str, np.ndarray]
) -> None:
    beyond = {
        series: ratio for series, ratio in deviations(got, stored).items() if not ratio <= 1.0
    }
    assert not beyond, (
        f"series beyond {RTOL:g} x peak + {ATOL:g} (deviation / tolerance): {beyond}"
    )
