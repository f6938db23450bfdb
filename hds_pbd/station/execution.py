"""The execution station: the closed HDS loop on the simulated Scorbot, as one Diagram.

:func:`MakeExecutionDiagram` wires::

    plant (Scorbot + spindle + supports, hydroelastic) -> sensors
      -> Process Monitor -> Event Path Planner -> Discrete Event Controller
      -> hybrid force-velocity controller -> plant

The Process Monitor sees the sensed pose and support forces only; a ground-truth labeller
(returned beside the diagram, not in it) scores the run from outside.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem

from hds_pbd.contact.formations import FormationCatalogue, load_spindle_catalogue
from hds_pbd.contact.geometry import spindle_task_model
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.localisation import SupportOffsetEstimator
from hds_pbd.contact.monitor_api import ContactMonitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.planner import Planner
from hds_pbd.plant.config import load_plant_scenario
from hds_pbd.plant.dimensions import DIMENSIONS
from hds_pbd.station.hybrid_control import MakeHybridControlDiagram
from hds_pbd.station.perturbations import (
    Perturbation,
    perturbed_dimensions,
    perturbed_task_model,
)
from hds_pbd.station.scenario import Scenario
from hds_pbd.station.task_station import TaskStation, load_task_station
from hds_pbd.systems.discrete_event_controller import DiscreteEventController
from hds_pbd.systems.event_log import ContactEventLogger
from hds_pbd.systems.event_path_planner import EventPathPlanner
from hds_pbd.systems.process_monitor import GroundTruthFormation, ProcessMonitor
from hds_pbd.systems.support_localiser import SupportLocaliser

__all__ = ["ExecutionHandles", "MakeExecutionDiagram", "SensorFault"]


@dc.dataclass
class ExecutionHandles:
    """The systems of an execution diagram that a run reads."""

    robot: Any
    monitor: Any
    planner: Any
    dec: Any
    truth: Any
    """A :class:`~hds_pbd.systems.GroundTruthFormation` used outside the diagram (its
    ``formation`` method on the robot's ``truth.spindle_pose`` and ``plant.contact_results``):
    scoring only, and a Python system in the diagram would cost the simulator every step."""
    logger: Any
    """The ``event_log`` (:class:`~hds_pbd.systems.event_log.ContactEventLogger`)."""
    pose_source: Any = None
    """The system whose output 0 (or ``sensors.spindle_pose``) is the sensed pose."""
    localiser: Any = None
    """The :class:`~hds_pbd.systems.SupportLocaliser`, when the scenario asks for one."""


class SensorFault(LeafSystem):
    """A pass-through of a 4-vector that reads NaN from ``t_fault`` (s) on.

    .. pydrake_system::

        name: SensorFault
        input_ports:
        - in
        output_ports:
        - out
    """

    def __init__(self, t_fault: float) -> None:
        super().__init__()
        self._t_fault = float(t_fault)
        self._in = self.DeclareVectorInputPort("in", 4)
        self.DeclareVectorOutputPort("out", 4, self._calc)

    def _calc(self, context: Context, output: BasicVector) -> None:
        if context.get_time() >= self._t_fault:
            output.SetFromVector(np.full(4, np.nan))
        else:
            output.SetFromVector(self._in.Eval(context))


def MakeExecutionDiagram(
    scenario: Scenario,
    planner: Planner,
    commands: Mapping[tuple[str, str], Any],
    *,
    perturbation: Perturbation | None = None,
    catalogue: FormationCatalogue | None = None,
    meshcat: Meshcat | None = None,
    monitor: ContactMonitor | None = None,
    contact_gaps: Mapping[tuple[str, str], float] | None = None,
    task: str | Path | TaskStation | None = None,
) -> tuple[Diagram, ExecutionHandles]:
    """The closed HDS loop on the Scorbot, as one Diagram.

    Parameters
    ----------
    scenario
        The run's settings: the plant scenario, the blocks' periods and parameters.
    planner
        An :class:`~hds_pbd.planner.Planner` (the disposition's costs).
    commands
        Per-event commands (:func:`~hds_pbd.control.synthesis.synthesise_commands`).
    perturbation
        The task's uncertainties for this run (default none).
    catalogue
        The formation catalogue (default the shipped spindle catalogue).
    meshcat
        Adds the scene's visualization.
    monitor
        The Process Monitor's algorithm (default
        ``make_monitor(scenario.process_monitor.monitor, noise)`` with the sensors' noise).
    contact_gaps
        With ``scenario.process_monitor.localise``: the gaps the demonstrations showed at
        each formation's loaded contacts (:attr:`hds_pbd.execution.Learned.gaps`); default
        none (every contact expected at the localiser's default gap).
    task
        A built task's directory (or :func:`~hds_pbd.station.task_station.load_task_station`
        of it) instead of the spindle: the Scorbot holds its part at its start pose, the
        monitor (default: the scenario's kind on the task's geometry and catalogue) and
        the controller read one force per load cell, the catalogue and the ground truth are
        the task's, the perturbation moves the task's world
        (:func:`~hds_pbd.station.perturbations.perturbed_task_model`), and in the goal
        formation a rigid part is held pressed into its contacts
        (:data:`RIGID_GOAL_PRESS_N`); the support localiser, when on, estimates where the
        task's fixtures are. The ``event_log`` then has one force input per load cell and
        logs :class:`~hds_pbd.systems.event_log.TaskEventRow` rows.

    Returns
    -------
    (Diagram, ExecutionHandles)
        Subsystems ``robot`` (plant, sensors, hybrid controller), ``monitor``,
        ``planner``, ``dec``, ``event_log`` (and ``localiser``); the handles' ``truth``
        labeller (scoring only) is outside the diagram.
    """
    p = perturbation or Perturbation()
    station = None
    if task is not None:
        station = task if isinstance(task, TaskStation) else load_task_station(task)
        catalogue = catalogue or station.catalogue
    catalogue = catalogue or load_spindle_catalogue()
    model = station.plant_model if station is not None else None
    cells = model.load_cells if model is not None else ("left", "right")
    plant_scenario = load_plant_scenario(scenario.plant)
    nominal = plant_scenario.sensors
    sensors = dc.replace(
        nominal,
        pose_std=list(p.pose_std) if p.pose_std is not None else nominal.pose_std,
        force_std=p.force_std if p.force_std is not None else nominal.force_std,
        seed=p.seed,
    )
    if "noise_block" in {f.name for f in dc.fields(sensors)}:
        sensors = dc.replace(sensors, noise_block=1000)
    plant_scenario = dc.replace(
        plant_scenario,
        sensors=sensors,
        initial_pose=list(DIMENSIONS.start_pose if model is None else model.start_pose),
        grasp=dc.replace(plant_scenario.grasp, offset=[float(v) for v in p.grasp_offset]),
    )
    periods = scenario.periods
    builder = DiagramBuilder()
    robot_diagram = MakeHybridControlDiagram(
        plant_scenario,
        None,
        period=periods.controller_period_s,
        plant_dims=perturbed_dimensions(p) if model is None else None,
        pose_bias=(*p.support_offset, 0.0, 0.0) if any(p.support_offset) else None,
        meshcat=meshcat,
        task=model,
        plant_task=perturbed_task_model(model, p) if model is not None else None,
    )
    robot = builder.AddNamedSystem("robot", robot_diagram)
    noise = {"pose_std": list(sensors.pose_std), "force_std": float(sensors.force_std)}
    kind = scenario.process_monitor.monitor
    if monitor is not None:
        algorithm = monitor
    elif station is not None:
        from hds_pbd.contact.task_contact import TaskContact, make_task_monitor

        contact = TaskContact(station.geometry, station.catalogue, station.directory)
        algorithm = make_task_monitor(kind, noise, contact)  # a learned one: the task's own
    else:
        algorithm = make_monitor(kind, noise)
    monitor = builder.AddNamedSystem(
        "monitor",
        ProcessMonitor(algorithm, period_s=periods.monitor_period_s, load_cells=cells),
    )
    pose = robot.GetOutputPort("sensors.spindle_pose")
    pose_source = robot
    if p.sensor_fault_s is not None:
        fault = builder.AddNamedSystem("sensor_fault", SensorFault(p.sensor_fault_s))
        builder.Connect(pose, fault.get_input_port())
        pose = fault.get_output_port()
        pose_source = fault
    forces = [robot.GetOutputPort(f"sensors.{cell}_force") for cell in cells]
    sensed_pose = pose
    localiser = None
    if scenario.process_monitor.localise:
        localiser = builder.AddNamedSystem(
            "localiser",
            SupportLocaliser(
                SupportOffsetEstimator(
                    catalogue,
                    station.geometry if station is not None else None,
                    pose_std=sensors.pose_std,
                    expected_gaps=contact_gaps,
                ),
                period_s=periods.monitor_period_s,
            ),
        )
        builder.Connect(pose, localiser.GetInputPort("spindle_pose"))
        for cell, port in zip(cells, forces, strict=True):
            builder.Connect(port, localiser.GetInputPort(f"{cell}_force"))
        builder.Connect(monitor.GetOutputPort("formation"), localiser.GetInputPort("formation"))
        pose = localiser.GetOutputPort("corrected_pose")
    builder.Connect(pose, monitor.GetInputPort("spindle_pose"))
    for cell, port in zip(cells, forces, strict=True):
        builder.Connect(port, monitor.GetInputPort(f"{cell}_force"))
    epp = builder.AddNamedSystem(
        "planner",
        EventPathPlanner(
            planner,
            period_s=periods.planner_period_s,
            failure_factor=scenario.planner.failure_factor,
            confirm_s=scenario.planner.confirm_s,
            restart_after_s=scenario.planner.restart_s,
            max_restarts=scenario.planner.max_restarts,
        ),
    )
    builder.Connect(monitor.GetOutputPort("formation"), epp.GetInputPort("formation"))
    dec = builder.AddNamedSystem(
        "dec",
        DiscreteEventController(
            commands,
            catalogue,
            period_s=periods.dec_period_s,
            stall_after_s=scenario.controller.stall_s,
            undemonstrated=scenario.controller.undemonstrated,
            reach_m=scenario.controller.reach_m,
            compression_gain=scenario.controller.compression_gain,
            compression_direction=_compression_direction(station),
            goal_press=_goal_press(station),
            geometry=station.geometry if station is not None else None,
        ),
    )
    builder.Connect(dec.GetOutputPort("stalls"), epp.GetInputPort("stalls"))
    builder.Connect(monitor.GetOutputPort("formation"), dec.GetInputPort("formation"))
    builder.Connect(epp.GetOutputPort("event_path"), dec.GetInputPort("event_path"))
    builder.Connect(pose, dec.GetInputPort("spindle_pose"))
    builder.Connect(dec.GetOutputPort("command"), robot.GetInputPort("controller.command"))
    # Scoring only: the formation in force from the simulator's privileged state. Kept out of
    # the diagram (the run labels the plant's outputs with it): every Python system in a
    # diagram costs the simulator a call at every step, whether or not it is read.
    if station is None:
        truth = GroundTruthFormation(robot_diagram.GetSubsystemByName("plant"))
    else:
        truth = GroundTruthFormation(
            robot_diagram.GetSubsystemByName("plant"),
            FormationLabeller(station.catalogue, station.geometry),
            load_cells=cells,
        )
    labels = {f.id: f.label for f in catalogue.formations}
    logger = builder.AddNamedSystem(
        "event_log",
        ContactEventLogger(period_s=periods.monitor_period_s, labels=labels, load_cells=cells),
    )
    builder.Connect(monitor.GetOutputPort("formation"), logger.GetInputPort("formation"))
    builder.Connect(sensed_pose, logger.GetInputPort("spindle_pose"))
    for cell, port in zip(cells, forces, strict=True):
        builder.Connect(port, logger.GetInputPort(f"{cell}_force"))
    diagram = builder.Build()
    diagram.set_name("execution")
    return diagram, ExecutionHandles(
        robot, monitor, epp, dec, truth, logger, pose_source, localiser
    )


RIGID_GOAL_PRESS_N = 4.0
"""How hard the robot holds a rigid part (one without a compliant element) into the goal
formation's contacts, N: let go, as the spindle is, it floats off its seat and the contacts
the monitor reads open (:attr:`~hds_pbd.control.dec_policy.DecParams.goal_press`). At 2 N
the force-controlled push on a rigid seat bounced to zero for a sample now and then, and the
monitor lost the goal (1 of 10 peg trials on design seeds); 4 N held it (14 of 14)."""


def _goal_press(station: TaskStation | None) -> float:
    """The DEC's push in the goal formation: 0 (let go) for a part with a compliant element
    (the spindle's spring settles it), :data:`RIGID_GOAL_PRESS_N` for a rigid part."""
    if station is None or station.geometry.task.part.compliance is not None:
        return 0.0
    return RIGID_GOAL_PRESS_N


def _compression_direction(station: TaskStation | None = None) -> tuple[float, float]:
    """The direction (part frame) in which the compliant element's vertices move as δ grows
    (the spindle's cap by default; (1, 0) for a rigid part, where δ stays 0)."""
    task = spindle_task_model() if station is None else station.geometry.task
    compliance = task.part.compliance
    return tuple(compliance.direction) if compliance is not None else (1.0, 0.0)
