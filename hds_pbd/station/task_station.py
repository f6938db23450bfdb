"""The Scorbot station of any built task: the arm holding the task's part under hybrid
force-velocity control, its sensors and the Process Monitor, as one Diagram.

:func:`load_task_station` reads a task directory (``hds-pbd task build``) into what the
station needs: the plant's models, the contact geometry and the formation catalogue.
:func:`MakeTaskStationDiagram` composes::

    plant (Scorbot + the task's part + fixtures, hydroelastic) -> sensors
      -> Process Monitor (one force input per load cell)
    command -> hybrid force-velocity controller -> plant

A ground-truth labeller (returned beside the diagram, not in it) scores from outside, as
in :func:`~hds_pbd.station.execution.MakeExecutionDiagram`.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydrake.systems.framework import Diagram, DiagramBuilder

from hds_pbd.contact.formations import FormationCatalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.monitor_api import ContactMonitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.contact.task_build import read_task_directory
from hds_pbd.contact.task_contact import load_task_contact
from hds_pbd.control.command import TaskCommand
from hds_pbd.plant.config import PlantScenario
from hds_pbd.plant.part_plant import TaskPlantModel
from hds_pbd.station.hybrid_control import MakeHybridControlDiagram, connect_command
from hds_pbd.systems.periods import HDS_PERIOD_S
from hds_pbd.systems.process_monitor import GroundTruthFormation, ProcessMonitor

__all__ = ["TaskStation", "TaskStationHandles", "MakeTaskStationDiagram", "load_task_station"]


@dc.dataclass(frozen=True)
class TaskStation:
    """What a station of a built task is made from.

    Attributes
    ----------
    directory
        The task directory.
    plant_model
        The plant's models and names (part, fixtures, load cells, grasp, workspace).
    geometry
        The task's contact geometry (its ``load_cells`` in the order of the forces).
    catalogue
        The formation catalogue.
    """

    directory: Path
    plant_model: TaskPlantModel
    geometry: TaskGeometry
    catalogue: FormationCatalogue

    @property
    def load_cells(self) -> tuple[str, ...]:
        """The fixtures on load cells, in the order of the force readings."""
        return self.plant_model.load_cells


def load_task_station(directory: str | Path) -> TaskStation:
    """Read a task directory (``hds-pbd task build``) into a :class:`TaskStation`.

    Raises
    ------
    InputError
        As :func:`~hds_pbd.contact.task_contact.load_task_contact`, naming the file.
    """
    directory = Path(directory)
    model = read_task_directory(directory).plant_model()
    contact = load_task_contact(directory)
    if tuple(contact.geometry.load_cells) != tuple(model.load_cells):  # one model file: never
        raise ValueError(
            f"{directory}: the geometry's load cells {contact.geometry.load_cells} are not "
            f"the plant's {model.load_cells}"
        )
    return TaskStation(directory, model, contact.geometry, contact.catalogue)


@dc.dataclass
class TaskStationHandles:
    """The systems of a task station that a run reads."""

    robot: Any
    """The plant, sensors and controller (:func:`MakeHybridControlDiagram` with the task)."""
    monitor: Any
    """The :class:`~hds_pbd.systems.ProcessMonitor`, one force input per load cell."""
    truth: Any
    """A :class:`~hds_pbd.systems.GroundTruthFormation` used outside the diagram (its
    ``formation`` method on the robot's ``truth.spindle_pose`` and
    ``plant.contact_results``): scoring only."""
    station: TaskStation


def MakeTaskStationDiagram(
    scenario: PlantScenario,
    task: str | Path | TaskStation,
    command: TaskCommand | Sequence[tuple[float, TaskCommand]] | None = None,
    *,
    monitor: ContactMonitor | None = None,
    monitor_period_s: float = HDS_PERIOD_S,
    controller_period_s: float | None = None,
    meshcat=None,
) -> tuple[Diagram, TaskStationHandles]:
    """The Scorbot holding a built task's part, its sensors, controller and Process Monitor.

    Parameters
    ----------
    scenario
        A ``"scorbot"`` plant scenario (physics, arm, grasp kind, sensor noise); its
        ``initial_pose``, when set, is the part's pose at t = 0 (task frame), else the
        model's start pose.
    task
        The task directory, or :func:`load_task_station` of it.
    command
        A constant command, a schedule of (start s, command), or ``None``: the
        controller's command input is exported as ``"controller.command"``.
    monitor
        The Process Monitor's algorithm; default the geometric monitor of the task's
        geometry and catalogue with the scenario's sensor noise.
    monitor_period_s
        The monitor's period, s.
    controller_period_s
        The controller's period, s (default the plant's time step).
    meshcat
        Adds the scene's visualization.

    Returns
    -------
    (Diagram, TaskStationHandles)
        Subsystems ``robot`` (output ports as :func:`MakeHybridControlDiagram`'s, the
        forces ``sensors.<fixture>_force`` per load cell), ``monitor`` (and ``command``);
        exported outputs ``monitor.formation`` and the robot's outputs by their names.
    """
    station = task if isinstance(task, TaskStation) else load_task_station(task)
    cells = station.load_cells
    period = controller_period_s or scenario.plant_config.time_step
    builder = DiagramBuilder()
    robot_diagram = MakeHybridControlDiagram(
        scenario, None, period=period, meshcat=meshcat, task=station.plant_model
    )
    robot = builder.AddNamedSystem("robot", robot_diagram)
    if monitor is None:
        s = scenario.sensors
        noise = {"pose_std": list(s.pose_std), "force_std": float(s.force_std)}
        monitor = make_monitor(
            "geometric", noise, geometry=station.geometry, catalogue=station.catalogue
        )
    pm = builder.AddNamedSystem(
        "monitor", ProcessMonitor(monitor, period_s=monitor_period_s, load_cells=cells)
    )
    builder.Connect(robot.GetOutputPort("sensors.spindle_pose"), pm.GetInputPort("spindle_pose"))
    for cell in cells:
        builder.Connect(
            robot.GetOutputPort(f"sensors.{cell}_force"), pm.GetInputPort(f"{cell}_force")
        )
    connect_command(builder, command, robot.GetInputPort("controller.command"))
    builder.ExportOutput(pm.GetOutputPort("formation"), "monitor.formation")
    for i in range(robot_diagram.num_output_ports()):
        name = robot_diagram.get_output_port(i).get_name()
        builder.ExportOutput(robot.GetOutputPort(name), name)
    truth = GroundTruthFormation(
        robot_diagram.GetSubsystemByName("plant"),
        FormationLabeller(station.catalogue, station.geometry),
        load_cells=cells,
    )
    diagram = builder.Build()
    diagram.set_name(f"station_{station.plant_model.name}")
    return diagram, TaskStationHandles(robot, pm, truth, station)
