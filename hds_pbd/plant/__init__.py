"""The plant of the spindle task (Scorbot ER-VII, compressible spindle, supports, sensors),
and the free-part plant of any task model.

Modules
-------
dimensions
    :data:`~hds_pbd.plant.dimensions.DIMENSIONS`, the single source of every dimension
    (frozen dataclasses, SI units), with the 2-D outlines of spindle, supports and rebates.
kinematics
    DH forward kinematics and task-plane IK of the Scorbot (NumPy only).
model_files
    SDFormat text generated from the dimensions, ``ConfigureParser``, ``MakeParser``.
task_sdf
    The SDFormat models of any task model (part, fixtures, meshes), for ``hds-pbd task
    build``.
part_plant
    :class:`~hds_pbd.plant.part_plant.TaskPlantModel`: a task's model files and the names
    in them (``spindle_plant_model``, ``task_plant_model``).
scorbot_task
    The Scorbot holding a task's part: its dimensions (robot base, task plane, finger
    gap), the part in the tool frame, the task-plane IK of the held part.
config
    :class:`~hds_pbd.plant.config.PlantScenario` and ``load_plant_scenario``
    (the bundled ``hds_pbd/data/scenarios/plant.yaml``).
builders
    ``MakeScorbotPartPlant``, ``MakeScorbotSpindlePlant``, ``MakeFreePartPlant``,
    ``MakeFreeSpindlePlant``, ``AddSpindleSensors``, ``AddSupportForceSplit``,
    ``MakeSpindlePlantDiagram``; the model instance names
    ``ARM_INSTANCE`` (the Scorbot, its motor joints), ``DRIVE_INSTANCE`` (its lash and flex
    joints, when backlash or joint compliance is on) and ``HAND_INSTANCE`` (the free
    spindle's hand).
sensors
    ``SpindlePoseSensor`` and ``SupportForceSensor`` LeafSystems (their noise: ``noise``).
motions
    The scripted insertion used by the benchmark and the recording.

The names below are re-exported, each loaded on first use (the builders import pydrake;
dimensions and kinematics do not).
"""

from importlib import import_module
from typing import Any

# Where each re-exported name lives. They load on first use (PEP 562), so that the
# Drake-free parts (dimensions, kinematics) import without pydrake.
_HOME = {
    "ARM_INSTANCE": "builders",
    "DRIVE_INSTANCE": "builders",
    "HAND_INSTANCE": "builders",
    "AddSpindleSensors": "builders",
    "AddSpindleVisualization": "builders",
    "AddSupportForceSplit": "builders",
    "MakeFreePartPlant": "builders",
    "MakeFreeSpindlePlant": "builders",
    "MakeScorbotPartPlant": "builders",
    "MakeScorbotSpindlePlant": "builders",
    "MakeSpindlePlant": "builders",
    "MakeSpindlePlantDiagram": "builders",
    "hold_desired_state": "builders",
    "initial_task_pose": "builders",
    "PlantScenario": "config",
    "load_plant_scenario": "config",
    "DIMENSIONS": "dimensions",
    "TaskDimensions": "dimensions",
    "ScorbotReachError": "kinematics",
    "scorbot_fk": "kinematics",
    "solve_spindle_ik": "kinematics",
    "ConfigureParser": "model_files",
    "MakeParser": "model_files",
    "TaskPlantModel": "part_plant",
    "spindle_plant_model": "part_plant",
    "task_plant_model": "part_plant",
    "part_in_tool": "scorbot_task",
    "solve_part_ik": "scorbot_task",
    "task_dimensions": "scorbot_task",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(import_module(f"hds_pbd.plant.{_HOME[name]}"), name)
    raise AttributeError(f"module 'hds_pbd.plant' has no attribute {name!r}")


__all__ = [
    "ARM_INSTANCE",
    "DIMENSIONS",
    "DRIVE_INSTANCE",
    "HAND_INSTANCE",
    "AddSpindleSensors",
    "AddSpindleVisualization",
    "AddSupportForceSplit",
    "ConfigureParser",
    "MakeFreePartPlant",
    "MakeFreeSpindlePlant",
    "MakeParser",
    "MakeScorbotPartPlant",
    "MakeScorbotSpindlePlant",
    "MakeSpindlePlant",
    "MakeSpindlePlantDiagram",
    "PlantScenario",
    "ScorbotReachError",
    "TaskDimensions",
    "TaskPlantModel",
    "hold_desired_state",
    "initial_task_pose",
    "load_plant_scenario",
    "part_in_tool",
    "scorbot_fk",
    "solve_part_ik",
    "solve_spindle_ik",
    "spindle_plant_model",
    "task_dimensions",
    "task_plant_model",
]
