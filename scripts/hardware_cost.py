"""What each part of the hardware costs on a 15 deg MuJoCo slew, against ideal hardware.

The Fig 3 smooth slew (15 deg, 5 s) on the MuJoCo plant at N segments, flown with each
part alone and with all of them: the modal damping tendons (one zeta, and a list), the
sensors (one shared 100 Hz sampling; a 10 Hz star tracker with a 100 Hz gyro and a
scale-factor error), the continuous rate limit, the bearing friction. The variants are run
round-robin ``--repeat`` times (so a change of machine load spreads over all of them);
the table gives each one's median wall time, its range, and the median over the ideal's.

    PYTHONPATH=$PWD python scripts/hardware_cost.py [--repeat 3] [--segments 14]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from spaceslew.params import ActuatorParams, Hardware, SensorParams, StructureParams
from spaceslew.params.hardware import load_spacecraft_file
from spaceslew.sim.scenario import FIG3_SETTINGS, rest_to_rest
from spaceslew.sim.simulate import run

EXAMPLE = "examples/hardware_example.toml"
TWO_RATES = SensorParams(
    attitude_sample_period=0.1, gyro_sample_period=0.01, attitude_delay_samples=1,
    gyro_delay_samples=1, attitude_noise=2.4e-5, gyro_angle_random_walk=4.4e-5,
    gyro_bias_instability=4.8e-6, gyro_scale_factor_error=3e-4,
)  # fmt: skip
FRICTION = ActuatorParams(coulomb_friction=5e-3, viscous_friction=1e-4, wheel_inertia=0.05)


def variants() -> dict[str, Hardware]:
    _, example = load_spacecraft_file(EXAMPLE)
    everything = dataclasses.replace(
        example,
        actuator=dataclasses.replace(
            example.actuator, coulomb_friction=5e-3, viscous_friction=1e-4,
            max_torque_rate=200.0,
        ),
        sensors=TWO_RATES,
    )  # fmt: skip
    return {
        "ideal": Hardware(),
        "damping tendons, zeta 0.005": Hardware(structure=StructureParams(damping_ratio=(0.005,))),
        "damping tendons, zeta (0.005, 0.01, 0.02)": Hardware(
            structure=StructureParams(damping_ratio=(0.005, 0.01, 0.02))
        ),
        "sensors, shared 100 Hz (example)": Hardware(sensors=example.sensors),
        "sensors, 10 Hz tracker + 100 Hz gyro + scale factor": Hardware(sensors=TWO_RATES),
        "continuous rate limit 200 N*m/s": Hardware(
            actuator=ActuatorParams(max_torque_rate=200.0)
        ),
        "bearing friction": Hardware(actuator=FRICTION),
        "example file": example,
        "example + friction + rate limit + two rates": everything,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--segments", type=int, default=14)
    args = parser.parse_args()
    base = rest_to_rest(
        15.0, plant="mujoco", settings=dict(FIG3_SETTINGS), duration=5.0,
        n_segments=args.segments,
    )  # fmt: skip
    cases = variants()
    for hardware in cases.values():  # build (and cache) every model before timing
        run(base.with_(hardware=hardware, duration=0.01))
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, hardware in cases.items():
            start = time.perf_counter()
            run(base.with_(hardware=hardware))
            times[name].append(time.perf_counter() - start)
    ideal = float(np.median(times["ideal"]))
    print(f"15 deg Fig 3 slew, MuJoCo N = {args.segments}, 5 s, {args.repeat} repeats")
    print(f"{'hardware':<48} {'median s':>9} {'range s':>15} {'x ideal':>8}")
    for name, values in times.items():
        median = float(np.median(values))
        spread = f"{min(values):.2f}-{max(values):.2f}"
        print(f"{name:<48} {median:>9.2f} {spread:>15} {median / ideal:>8.2f}")


if __name__ == "__main__":
    main()
