"""The Python API: a scenario, its run, the result; then the same slew with your own law.

    python examples/python_api.py

A :class:`~spaceslew.sim.scenario.Scenario` is frozen; ``with_`` returns a changed copy.
:func:`~spaceslew.sim.run` flies it and returns a
:class:`~spaceslew.sim.results.SlewResult`: typed series (SI units), metrics, metadata.
"""

from pathlib import Path

import numpy as np

from spaceslew.params import load_spacecraft_file
from spaceslew.sim import rest_to_rest, run

HERE = Path(__file__).parent

# The paper's 15 deg rest-to-rest slew (Fig 3 settings) on the modal reference plant.
scenario = rest_to_rest(15.0).with_(plant="modal")
result = run(scenario)
metrics = result.metrics()
print(
    f"smooth law: settles at {metrics['settle_time']:.3f} s = "
    f"{metrics['settle_time'] / metrics['t_rigid']:.2f} t_rigid, "
    f"residual elastic energy {metrics['residual_elastic_energy']:.2e} J"
)
# Every series is a numpy array over the control samples: t (s), hub_angle (rad),
# torque (N·m), elastic_energy (J), ... (SlewResult.series).
print(f"peak torque {np.max(np.abs(result.torque)):.2f} N·m over {result.t[-1]:.1f} s")

# The same slew on the example spacecraft as flown, with the example PD law.
spacecraft, hardware = load_spacecraft_file(HERE / "spacecraft.toml")
mine = scenario.with_(
    spacecraft=spacecraft, hardware=hardware, law=f"{HERE / 'my_law.py'}:PD", settings={}
)
metrics = run(mine).metrics()
print(
    f"PD law on examples/spacecraft.toml: settle {metrics['settle_time']:.3f} s, "
    f"peak torque {metrics['peak_torque']:.2f} N·m"
)
