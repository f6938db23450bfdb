"""Stations: the plant, its sensors and the HDS blocks composed into one Diagram.

The top of the Drake side (as Drake's ``hardware_sim`` has ``MakeHardwareStation``): a
station calls down into :mod:`hds_pbd.plant`, :mod:`hds_pbd.control` and
:mod:`hds_pbd.systems`; nothing below imports it.

Modules
-------
hybrid_control
    ``MakeHybridControlDiagram``: the Scorbot holding the spindle under hybrid
    force-velocity control, with its command source.
execution
    ``MakeExecutionDiagram``: the closed HDS loop (monitor, planner, DEC, controller).
task_station
    ``MakeTaskStationDiagram``: the Scorbot holding a built task's part, its sensors,
    controller and Process Monitor per load cell (``load_task_station(DIR)``).
meshcat
    Whether Meshcat's local server is allowed; a run recorded as a replay page.
scenario
    :class:`~hds_pbd.station.scenario.Scenario`, the run's settings: one typed tree of the
    plant scenario's name, the blocks' periods and parameters, the run's limits, and the
    task's perturbations (imports ``pydrake.common`` for their schema).
perturbations
    :class:`~hds_pbd.station.perturbations.PerturbationDistribution`: Drake's schema
    distributions of the task's uncertainties, their seeded sampling into a
    :class:`~hds_pbd.station.perturbations.Perturbation`, and the perturbed task.

The names below are re-exported, each loaded on first use.
"""

from importlib import import_module
from typing import Any

_HOME = {
    "MakeHybridControlDiagram": "hybrid_control",
    "intersample_damped": "hybrid_control",
    "torque_controlled": "hybrid_control",
    "ExecutionHandles": "execution",
    "MakeExecutionDiagram": "execution",
    "SensorFault": "execution",
    "MakeTaskStationDiagram": "task_station",
    "TaskStation": "task_station",
    "TaskStationHandles": "task_station",
    "load_task_station": "task_station",
    "EXECUTION_SCENARIOS": "scenario",
    "Scenario": "scenario",
    "load_scenario": "scenario",
    "Perturbation": "perturbations",
    "PerturbationDistribution": "perturbations",
    "load_perturbation_distribution": "perturbations",
    "sample_perturbation": "perturbations",
}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        return getattr(import_module(f"hds_pbd.station.{_HOME[name]}"), name)
    raise AttributeError(f"module 'hds_pbd.station' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_HOME})


__all__ = sorted(_HOME)
