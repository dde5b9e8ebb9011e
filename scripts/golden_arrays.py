"""Record this machine's numerical stack in a golden file: the digests of its runs (when
no digests exist for this stack) and, once, the stored arrays that other stacks are
compared with (tests/golden_check.py). Existing digests and arrays are never replaced:
a run that disagrees with digests already made on this stack is reported and fails.

    python scripts/golden_arrays.py layout_move --note "the same runs at commit ... "

Run it only on a stack whose runs are known to equal the golden ones bit for bit (for
example by running the commit that made the digests on the same machine).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import golden_check as gc  # noqa: E402

#: Runs compared only up to their first torque reversal (the bang-bang law chatters
#: from there; tests/test_golden_outputs.py says why).
CHATTERING = {"layout_move": {"bb_modal"}, "ideal_hardware": {"bang-bang/modal"}}
#: Summary metrics of a chattering run that are fixed before its first reversal.
BEFORE_REVERSAL = ("plant", "law", "n_segments", "duration", "t_rigid", "peak_torque")


def _layout_runs() -> dict[str, tuple[dict[str, np.ndarray], dict[str, Any]]]:
    from layout_move_runs import ADDED_SERIES, SCENARIOS, arrays_and_summary

    runs = {}
    for name, make in SCENARIOS.items():
        arrays, summary = arrays_and_summary(make())
        runs[name] = ({k: v for k, v in arrays.items() if k not in ADDED_SERIES}, summary)
    return runs


def _ideal_runs(golden: dict) -> dict[str, tuple[dict[str, np.ndarray], None]]:
    from ideal_hardware_runs import RUNS

    keys = golden["digests"][0]["runs"]
    return {
        name: ({k: v for k, v in run().items() if k in keys[name]}, None)
        for name, run in RUNS.items()
    }


def _before_first_reversal(torque: np.ndarray) -> int:
    """Index of the last sample before the torque first changes sign (the reversal's own
    sample is where the switching function is nearest zero: its sign is rounding's)."""
    return int(np.flatnonzero(np.diff(np.sign(torque)))[0])


def _stored(name: str, run: str, arrays: dict[str, np.ndarray]) -> tuple[dict, float | None]:
    stored = {k: gc.subsample(v) for k, v in arrays.items()}
    if run not in CHATTERING[name]:
        return stored, None
    last = _before_first_reversal(arrays["torque"])
    keep = int(np.count_nonzero(np.arange(len(arrays["torque"]))[:: gc.STRIDE] <= last))
    return {k: v[:keep] for k, v in stored.items()}, float(arrays["t"][last])


def record(name: str, note: str) -> bool:
    path = gc.GOLDEN_DIR / f"{name}.json"
    golden = json.loads(path.read_text())
    stack = gc.current_stack(blas_threads=1 if name == "ideal_hardware" else None)
    runs = _layout_runs() if name == "layout_move" else _ideal_runs(golden)
    digests = {}
    for run, (arrays, summary) in runs.items():
        hashed = {k: gc.digest(v) for k, v in arrays.items()}
        digests[run] = hashed if summary is None else {"arrays": hashed, "summary": summary}
    known = gc.digests_for(golden, stack)
    if known is not None:
        same = json.loads(json.dumps(digests)) == known
        print(f"{name}: digests for this stack exist; this run {'matches' if same else 'DIFFERS'}")
        return same
    golden["digests"].append({"stack": stack, "note": note, "runs": digests})
    if "arrays" not in golden:
        stored, until = {}, {}
        for run, (arrays, _) in runs.items():
            stored[run], t_end = _stored(name, run, arrays)
            if t_end is not None:
                until[run] = t_end
        gc.save_arrays(name, stored)
        section = {"file": f"{name}.npz", "stack": stack, "note": note, "compared_until_s": until}
        if name == "layout_move":
            section["summary"] = {
                run: {k: v for k, v in s.items() if run not in until or k in BEFORE_REVERSAL}
                for run, (_, s) in runs.items()
            }
        golden["arrays"] = section
    path.write_text(json.dumps(golden, indent=1) + "\n")
    print(f"{name}: recorded this stack's digests (and, the first time, the stored arrays)")
    return True


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "name", choices=sorted(CHATTERING), help="golden file (tests/golden/NAME.json)"
    )
    parser.add_argument(
        "--note", required=True, help="how the runs are known to be the golden ones"
    )
    args = parser.parse_args()
    return 0 if record(args.name, args.note) else 1


if __name__ == "__main__":
    sys.exit(main())
