"""Run the bit-identity and numerics-sensitive tests under a second OpenBLAS kernel and
with 1 and 2 BLAS threads, each in its own subprocess; print one line per configuration
and exit 0 only if every one passed.

The second kernel is Haswell or Sandybridge, whichever this machine is not already using
and whose instructions its CPU has (``/proc/cpuinfo`` flags: Haswell needs avx2 and fma,
Sandybridge avx; forcing a kernel the CPU lacks crashes). The kernel and thread count are
set here, through ``OPENBLAS_CORETYPE`` and ``OPENBLAS_NUM_THREADS`` in the subprocesses'
environment, never in the tests: the tests must hold on any kernel by design.

    python scripts/portability_check.py [--python PYTHON]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The tests whose numbers depend on the BLAS kernel or thread count: the golden outputs
#: (digests on their stack, stored arrays elsewhere) and the tests with margins derived
#: from a numerical error bound.
TESTS = (
    "tests/test_golden_outputs.py",
    "tests/test_ideal_hardware.py",
    "tests/test_models_checked_in.py",
    "tests/test_rotating_modal.py::test_clamped_beam_in_plane_frequency_shift_is_southwell_minus_one",
    "tests/test_mjcf.py::test_stability_limit_is_where_rk4_diverges",
)

#: OpenBLAS kernel -> the /proc/cpuinfo flags it needs.
KERNEL_FLAGS = {"Haswell": {"avx", "avx2", "fma"}, "Sandybridge": {"avx"}}

_PROBE = (
    "import json, numpy, scipy.linalg, threadpoolctl; "
    "blas = [i for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas']; "
    "print(json.dumps([[i['architecture'], i['num_threads']] for i in blas]))"
)


def cpu_flags(cpuinfo: Path = Path("/proc/cpuinfo")) -> set[str]:
    """The CPU's instruction-set flags (first processor)."""
    for line in cpuinfo.read_text().splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    raise SystemExit(f"portability_check: no 'flags' line in {cpuinfo}")


def blas_in_use(python: str, env: dict[str, str]) -> list[list]:
    """[[kernel, threads], ...] of each BLAS library numpy and scipy load under ``env``."""
    out = subprocess.run([python, "-c", _PROBE], env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"portability_check: BLAS probe failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def second_kernel(default: str, flags: set[str]) -> str:
    """The other of Haswell and Sandybridge that this CPU can run."""
    for kernel, needs in KERNEL_FLAGS.items():
        if kernel != default and needs <= flags:
            return kernel
    raise SystemExit(
        f"portability_check: the CPU (default kernel {default}) has no second kernel among "
        f"{sorted(KERNEL_FLAGS)} (flags needed: {KERNEL_FLAGS})"
    )


def took_effect(extra: dict[str, str], in_use: list[list]) -> bool:
    """Whether every BLAS library runs the kernel and thread count ``extra`` asks for."""
    kernel, threads = extra.get("OPENBLAS_CORETYPE"), extra.get("OPENBLAS_NUM_THREADS")
    return all(
        (kernel is None or got_kernel == kernel) and (threads is None or got == int(threads))
        for got_kernel, got in in_use
    )


def run_tests(python: str, env: dict[str, str]) -> tuple[bool, str, float]:
    """(passed, pytest's last line, wall seconds) of TESTS under ``env``."""
    start = time.monotonic()
    command = [python, "-m", "pytest", "-p", "no:cacheprovider", "-rfE", *TESTS]
    out = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    lines = [line for line in out.stdout.splitlines() if line.strip()]
    summary = lines[-1] if lines else out.stderr.strip()[-200:]
    failed = [line for line in lines if line.startswith(("FAILED", "ERROR"))]
    return out.returncode == 0, "\n    ".join([summary, *failed]), time.monotonic() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--python", default=sys.executable, help="interpreter (default: this one)")
    args = parser.parse_args()
    base = dict(os.environ)
    base.setdefault("MPLBACKEND", "Agg")
    default = blas_in_use(args.python, base)
    kernel = second_kernel(default[0][0], cpu_flags())
    print(f"default BLAS (kernel, threads): {default}; second kernel: {kernel}")
    configs = {
        f"OPENBLAS_CORETYPE={kernel}": {"OPENBLAS_CORETYPE": kernel},
        "OPENBLAS_NUM_THREADS=1": {"OPENBLAS_NUM_THREADS": "1"},
        "OPENBLAS_NUM_THREADS=2": {"OPENBLAS_NUM_THREADS": "2"},
    }
    results = []
    for name, extra in configs.items():
        env = base | extra
        in_use = blas_in_use(args.python, env)
        if not took_effect(extra, in_use):
            print(f"FAIL  {name:28s} BLAS {in_use}: the setting did not take effect")
            results.append(False)
            continue
        passed, summary, seconds = run_tests(args.python, env)
        results.append(passed)
        verdict = "PASS" if passed else "FAIL"
        print(f"{verdict}  {name:28s} BLAS {in_use}  {seconds:5.0f} s  {summary}")
    print("portability check: " + ("passed" if all(results) else "FAILED"))
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
