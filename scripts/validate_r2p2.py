"""Cross-validate the two R2P2 plants under the hardware of an R2P2 file.

Flies both scenarios' 10 deg slews of B on MuJoCo and on the rigid two-body model, ideal
and with the file's hardware (its seeds when the sensors are noisy), on a stiffened B
(:func:`spaceslew.studies.validate_r2p2.stiffened`, where the two plants are the same
system) unless ``--flexible``, and prints the report (docs/hardware.md, "The R2P2 system").

    PYTHONPATH=$PWD python scripts/validate_r2p2.py --params examples/hardware_example.toml \
        [--segments 2] [--control-dt 0.002] [--seeds 2] [--flexible] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

from spaceslew.r2p2.hardware import load_r2p2_file
from spaceslew.studies.validate import format_report
from spaceslew.studies.validate_r2p2 import r2p2_cases, stiffened, validate_r2p2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", required=True, help="an R2P2 file (its hardware tables)")
    parser.add_argument("--segments", type=int, default=2, help="MuJoCo segments (default 2)")
    parser.add_argument("--control-dt", type=float, default=2e-3, help="s (default 0.002)")
    parser.add_argument("--seeds", type=int, default=2, help="noise seeds (default 2)")
    parser.add_argument("--flexible", action="store_true", help="B as given, not stiffened")
    parser.add_argument("--json", action="store_true", help="the report as JSON")
    args = parser.parse_args()
    params, hardware = load_r2p2_file(args.params)
    flown = params if args.flexible else stiffened(params)
    start = time.perf_counter()
    report = validate_r2p2(
        hardware,
        flown,
        cases=r2p2_cases(flown, args.segments, args.control_dt),
        seeds=args.seeds,
        n_segments=args.segments,
        source=args.params,
    )
    if args.json:
        print(json.dumps(report.to_dict(), indent=1))
    else:
        print(format_report(report))
    body = "B as given" if args.flexible else "B stiffened"
    print(f"wall {time.perf_counter() - start:.0f} s ({body})")


if __name__ == "__main__":
    main()
