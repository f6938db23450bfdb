"""Diagram builder: the Scorbot holding the spindle under hybrid force-velocity control."""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantValueSource, ConstantVectorSource

from hds_pbd.control.command import TaskCommand
from hds_pbd.control.hybrid import HybridGains
from hds_pbd.plant.builders import (
    ARM_INSTANCE,
    AddSpindleSensors,
    AddSpindleVisualization,
    AddSupportForceSplit,
    MakeScorbotPartPlant,
    MakeScorbotSpindlePlant,
)
from hds_pbd.plant.config import PlantScenario
from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.part_plant import TaskPlantModel
from hds_pbd.systems.hybrid_controller import HybridForceVelocityController, TaskCommandSchedule
from hds_pbd.systems.periods import CONTROLLER_PERIOD_S

__all__ = [
    "MakeHybridControlDiagram",
    "connect_command",
    "intersample_damped",
    "torque_controlled",
]


def connect_command(
    builder: DiagramBuilder,
    command: TaskCommand | Sequence[tuple[float, TaskCommand]] | None,
    port: Any,
) -> None:
    """Feed a controller's ``command`` input ``port``: exported as the diagram's
    ``controller.command`` input when ``command`` is ``None``, else from a constant
    :class:`TaskCommand` or a schedule of ``(time s, command)`` pairs (a subsystem named
    ``command``)."""
    if command is None:
        builder.ExportInput(port, "controller.command")
        return
    if isinstance(command, TaskCommand):
        source = ConstantValueSource(AbstractValue.Make(command))
    else:
        source = TaskCommandSchedule(command)
    builder.AddNamedSystem("command", source)
    builder.Connect(source.get_output_port(0), port)


def torque_controlled(scenario: PlantScenario) -> PlantScenario:
    """The scenario with the arm's joint PD and gravity compensation off.

    With pydrake 1.51 an actuator that has PD gains ignores the actuation input while the
    desired-state input is unconnected, so the gains are zeroed: the actuation input (the
    controller's torques) is then all the arm gets.
    """
    arm = dc.replace(scenario.arm, kp=[0.0] * 5, kd=[0.0] * 5, gravity_compensation=False)
    return dc.replace(scenario, arm=arm)


def intersample_damped(scenario: PlantScenario, damping: Sequence[float]) -> PlantScenario:
    """The scenario with the arm's actuators a pure implicit damper, gravity compensation off.

    ``kp = 0``, ``kd = damping`` (N·m·s/rad, base to roll): with the desired-state input
    holding the controller's sampled state (q_k, q̇_k), SAP adds ``−kd (q̇ − q̇_k)`` to the
    actuation input (the controller's torques), within the effort limits.
    """
    kd = [float(d) for d in damping]
    if len(kd) != 5 or not all(np.isfinite(kd)) or min(kd) < 0:
        raise ValueError(f"intersample damping needs 5 finite values >= 0, got {damping!r}")
    arm = dc.replace(scenario.arm, kp=[0.0] * 5, kd=kd, gravity_compensation=False)
    return dc.replace(scenario, arm=arm)


def MakeHybridControlDiagram(
    scenario: PlantScenario,
    command: TaskCommand | Sequence[tuple[float, TaskCommand]] | None,
    *,
    gains: HybridGains | None = None,
    period: float = CONTROLLER_PERIOD_S,
    meshcat=None,
    dims: TaskDimensions = DIMENSIONS,
    plant_dims: TaskDimensions | None = None,
    pose_bias: Sequence[float] | None = None,
    intersample_damping: bool | None = None,
    task: TaskPlantModel | None = None,
    plant_task: TaskPlantModel | None = None,
) -> Diagram:
    """Plant (Scorbot holding the spindle) + sensors + hybrid force-velocity controller.

    Parameters
    ----------
    scenario : PlantScenario
        A ``"scorbot"`` scenario; the arm's PD gains and gravity compensation are turned off
        (:func:`torque_controlled`) so that the controller owns the joint torques, or, with
        the inter-sample damping, replaced by a pure damping (:func:`intersample_damped`).
    command : TaskCommand, sequence of (float, TaskCommand), or None
        A constant command (system ``"command"``), a schedule of (start time s, command)
        (:class:`~hds_pbd.systems.hybrid_controller.TaskCommandSchedule`), or ``None``: the
        controller's command input is then exported as ``"controller.command"``.
    gains : HybridGains, optional
        Controller gains (default :class:`HybridGains`).
    period : float
        Controller update period, s.
    intersample_damping : bool, optional
        Wire the controller's sampled state to the plant's desired-state input, the
        actuators' PD being the damping ``controller.intersample_damping()`` (see
        :mod:`hds_pbd.systems.hybrid_controller`): the law's torque at each update, SAP's
        implicit damping of the velocity change between updates. Default: on when
        ``period`` is longer than the plant's time step (a controller at the step has no
        inter-sample motion to damp).
    meshcat : pydrake.geometry.Meshcat, optional
        Adds the scene and contact visualization.
    dims : TaskDimensions
        The dimensions the controller's model assumes.
    plant_dims : TaskDimensions, optional
        The dimensions the simulated world has, when they differ from ``dims`` (a
        perturbed task: spring stiffness, friction, robot placement); default ``dims``.
    pose_bias : sequence of float, shape (4,), optional
        Added to the sensed spindle pose (x m, y m, θ rad, δ m): a position sensor whose
        frame is off the supports' (with the robot's base moved by the opposite amount,
        the supports are displaced relative to sensor and robot).
    task : TaskPlantModel, optional
        Another task's part and fixtures (``read_task_directory(DIR).plant_model()``):
        the Scorbot holds its part (:func:`~hds_pbd.plant.builders.MakeScorbotPartPlant`),
        the sensors read its part and load cells, the force outputs are
        ``sensors.<fixture>_force`` per load cell. ``dims`` and ``plant_dims`` then give
        the arm only. Default: the spindle.
    plant_task : TaskPlantModel, optional
        With ``task``: the task's world as simulated, when it differs from the model the
        controller assumes (:func:`~hds_pbd.station.perturbations.perturbed_task_model`:
        friction, spring, robot placement); default ``task``.

    Returns
    -------
    Diagram
        Subsystems ``"plant"``, ``"scene_graph"``, ``"spindle_pose_sensor"``,
        ``"support_force_sensor"``, ``"controller"`` (and ``"command"``). Output ports:
        ``sensors.spindle_pose`` (4), ``sensors.left_force`` (2),
        ``sensors.right_force`` (2), ``truth.spindle_pose`` (4),
        ``controller.joint_torques`` (5), ``controller.task_velocity`` (3),
        ``controller.integrals`` (6), ``plant.scorbot_state`` (10), ``plant.state``,
        ``plant.contact_results``. ``controller.joint_torques`` is the law's torque held
        from the last update; with the inter-sample damping the arm also gets
        ``−kd (q̇ − q̇_k)`` from its actuators' PD.
    """
    if scenario.kind != "scorbot":
        raise ValueError(
            f"MakeHybridControlDiagram needs a 'scorbot' scenario, got {scenario.kind!r}"
        )
    if intersample_damping is None:
        intersample_damping = period > 1.5 * scenario.plant_config.time_step
    controller = HybridForceVelocityController(gains, period=period, dims=dims, task=task)
    if intersample_damping:
        scenario = intersample_damped(scenario, controller.intersample_damping())
    else:
        scenario = torque_controlled(scenario)
    builder = DiagramBuilder()
    if task is None:
        plant, scene_graph = MakeScorbotSpindlePlant(scenario, builder, plant_dims or dims)
    else:
        world = plant_task or task
        plant, scene_graph = MakeScorbotPartPlant(scenario, builder, world, plant_dims or dims)
    arm = plant.GetModelInstanceByName(ARM_INSTANCE)
    pose, force = AddSpindleSensors(scenario, builder, plant, plant_task or task)
    cells = ("left", "right") if task is None else task.load_cells
    builder.AddNamedSystem("controller", controller)
    if intersample_damping:
        builder.Connect(
            controller.GetOutputPort("desired_state"), plant.get_desired_state_input_port(arm)
        )
    builder.Connect(plant.get_state_output_port(arm), controller.GetInputPort("scorbot_state"))
    split = AddSupportForceSplit(builder, force, len(cells))
    for k, cell in enumerate(cells):
        builder.Connect(split.get_output_port(k), controller.GetInputPort(f"{cell}_force"))
    builder.Connect(controller.GetOutputPort("joint_torques"), plant.get_actuation_input_port(arm))
    connect_command(builder, command, controller.GetInputPort("command"))
    measured = pose.GetOutputPort("spindle_pose")
    if pose_bias is not None:
        bias = np.asarray(pose_bias, float).reshape(4)
        adder = builder.AddNamedSystem("pose_bias", Adder(2, 4))
        offset = builder.AddNamedSystem("pose_offset", ConstantVectorSource(bias))
        builder.Connect(measured, adder.get_input_port(0))
        builder.Connect(offset.get_output_port(), adder.get_input_port(1))
        measured = adder.get_output_port()
    builder.ExportOutput(measured, "sensors.spindle_pose")
    for k, cell in enumerate(cells):
        builder.ExportOutput(split.get_output_port(k), f"sensors.{cell}_force")
    builder.ExportOutput(pose.GetOutputPort("true_pose"), "truth.spindle_pose")
    builder.ExportOutput(controller.GetOutputPort("joint_torques"), "controller.joint_torques")
    builder.ExportOutput(controller.GetOutputPort("task_velocity"), "controller.task_velocity")
    builder.ExportOutput(controller.GetOutputPort("integrals"), "controller.integrals")
    builder.ExportOutput(plant.get_state_output_port(arm), "plant.scorbot_state")
    builder.ExportOutput(plant.get_state_output_port(), "plant.state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "plant.contact_results")
    if meshcat is not None:
        AddSpindleVisualization(builder, plant, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name("hybrid_control")
    return diagram
