"""What the hardware costs on an R2P2 slew, against ideal hardware.

The synchronised 10 deg slew of the two-body system (its default duration) on the MuJoCo
plant at N segments and on the rigid plant, flown ideal, with B's modal damping tendons
alone, and with docs/hardware.md's whole example file; the variants run round-robin
``--repeat`` times, and the table gives each one's median wall time, its range, and the
median over the ideal's of the same plant.

    PYTHONPATH=$PWD python scripts/r2p2_hardware_cost.py [--repeat 3] [--segments 10]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from spaceslew.params import Hardware
from spaceslew.r2p2.hardware import load_r2p2_file
from spaceslew.r2p2.scenario import R2P2Scenario
from spaceslew.r2p2.simulate import run

EXAMPLE = "examples/hardware_example.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--segments", type=int, default=10)
    args = parser.parse_args()
    _, example = load_r2p2_file(EXAMPLE)
    variants = {
        "ideal": Hardware(),
        "damping tendons": Hardware(structure=example.structure),
        "the example file": example,
    }
    times: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.repeat):
        for plant in ("mujoco", "rigid"):
            for name, hardware in variants.items():
                if plant == "rigid" and name == "damping tendons":
                    continue  # the rigid plant has no flexible mode
                scenario = R2P2Scenario(plant=plant, n_segments=args.segments, hardware=hardware)
                start = time.perf_counter()
                run(scenario.with_(n_segments=None) if plant == "rigid" else scenario)
                times.setdefault((plant, name), []).append(time.perf_counter() - start)
    print("| plant | hardware | median s | range s | x ideal |\n|---|---|---|---|---|")
    for (plant, name), values in times.items():
        ideal = float(np.median(times[(plant, "ideal")]))
        median = float(np.median(values))
        print(f"| {plant} | {name} | {median:.2f} | {min(values):.2f}-{max(values):.2f} | "
              f"{median / ideal:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
