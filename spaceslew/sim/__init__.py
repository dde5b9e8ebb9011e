"""Simulation of the flexible spacecraft: scenarios, the plants by name (``plant_registry``:
MuJoCo through dm_control, modal, rotating modal), the hardware around them
(``hardware``: the reaction wheel's drive of ``actuator``, the ``sensors``), the
dm_control task, the closed loop, results and metrics; and the batched forms of plants
and loop (many runs in lockstep: the ``batch_plant`` protocol, ``batch_modal``,
``batch_mujoco`` on ``mujoco.batch``, ``batch_loop``, ``batch_run``).
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "Scenario": "spaceslew.sim.scenario",
    "rest_to_rest": "spaceslew.sim.scenario",
    "fig6_tracking": "spaceslew.sim.scenario",
    "PLANTS": "spaceslew.sim.scenario",
    "PLANT_TABLE": "spaceslew.sim.plant_registry",
    "BATCH_PLANTS": "spaceslew.sim.plant_registry",
    "PlantEntry": "spaceslew.sim.plant_registry",
    "plant_entry": "spaceslew.sim.plant_registry",
    "build_plant": "spaceslew.sim.plant_registry",
    "build_batch_plant": "spaceslew.sim.plant_registry",
    "BatchPlant": "spaceslew.sim.batch_plant",
    "HardwareWrapper": "spaceslew.sim.hardware",
    "BatchRuns": "spaceslew.sim.batch_run",
    "run_group": "spaceslew.sim.batch_run",
    "MujocoPlant": "spaceslew.sim.plants",
    "ModalReferencePlant": "spaceslew.sim.plants",
    "RotatingReferencePlant": "spaceslew.sim.plants",
    "Plant": "spaceslew.sim.plants",
    "PlantSample": "spaceslew.sim.plants",
    "SlewTask": "spaceslew.sim.task",
    "make_environment": "spaceslew.sim.task",
    "closed_loop": "spaceslew.sim.loop",
    "control_steps": "spaceslew.sim.loop",
    "run": "spaceslew.sim.simulate",
    "slew": "spaceslew.sim.simulate",
    "SlewResult": "spaceslew.sim.results",
    "load_result": "spaceslew.sim.results",
    "save_result": "spaceslew.sim.results",
    "BatchModalPlant": "spaceslew.sim.batch_modal",
    "BatchMujocoPlant": "spaceslew.sim.batch_mujoco",
    "run_batch": "spaceslew.sim.batch_loop",
    "Drive": "spaceslew.sim.actuator",
    "WheelTracker": "spaceslew.sim.actuator",
    "build_drive": "spaceslew.sim.actuator",
    "build_batch_drive": "spaceslew.sim.actuator",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
