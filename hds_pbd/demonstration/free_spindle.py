"""The free-part diagram shared by the simulated demonstrator and teleoperation.

The ``free_spindle`` plant (the part on x, y, θ joints driven by a "hand", SAP's implicit
PD toward a desired state), its sensors, and a noise-free load-cell sensor for the ground
truth; the hand's driver (a plan or an input device) is the caller's. The part is the
spindle by default, or that of any built task (:func:`AddFreePart` with a
:class:`~hds_pbd.plant.part_plant.TaskPlantModel`, e.g. ``read_task_directory(DIR)
.plant_model()``). :func:`session_samples` turns the logged signals
(:meth:`FreeSpindle.logged_ports`) into the recording writer's samples.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort

from hds_pbd.plant.builders import HAND_INSTANCE, AddSpindleSensors, MakeFreePartPlant
from hds_pbd.plant.config import PlantScenario
from hds_pbd.plant.part_plant import TaskPlantModel, spindle_plant_model
from hds_pbd.plant.sensors import SupportForceSensor

if TYPE_CHECKING:
    from hds_pbd.demonstration.writer import SessionSamples

__all__ = [
    "HAND_VELOCITY_JOINTS",
    "FreeSpindle",
    "AddFreePart",
    "AddFreeSpindle",
    "hand_velocity_indices",
    "logged_names",
    "session_samples",
]

HAND_VELOCITY_JOINTS = ("hand_x", "hand_y", "hand_theta", "spindle_cap_slider")
"""The joints whose velocities a recording holds as vx, vy, vtheta, vdelta."""


@dc.dataclass(frozen=True)
class FreeSpindle:
    """The systems :func:`AddFreeSpindle` added, and the hand's model instance."""

    plant: Any
    scene_graph: Any
    pose_sensor: Any
    force_sensor: Any
    truth_force: Any
    """A noise-free :class:`~hds_pbd.plant.sensors.SupportForceSensor` (the ground truth's)."""
    hand: Any
    """The hand's model instance (its desired-state input drives the part)."""
    model: TaskPlantModel | None = None
    """The task's plant model (``None``: the spindle's)."""

    def logged_ports(self) -> dict[str, OutputPort]:
        """The signals a recording is made of, by log name (:func:`logged_names`), in
        recording order: ``pose``, ``fl``, ``fr`` (sensed), ``true_pose``, ``tfl``, ``tfr``
        (true), ``state`` (the plant's) and ``act`` (the hand's net actuation). For a task
        whose load cells are not the spindle's ``left`` and ``right``, ``f_<fixture>`` and
        ``tf_<fixture>`` take the place of ``fl``, ``fr``, ``tfl`` and ``tfr``."""
        cells = self.model.load_cells if self.model is not None else ("left", "right")
        ports = [self.pose_sensor.GetOutputPort("spindle_pose")]
        ports += [self.force_sensor.GetOutputPort(f"{name}_force") for name in cells]
        ports.append(self.pose_sensor.GetOutputPort("true_pose"))
        ports += [self.truth_force.GetOutputPort(f"{name}_force") for name in cells]
        ports += [
            self.plant.get_state_output_port(),
            self.plant.get_net_actuation_output_port(self.hand),
        ]
        return dict(zip(logged_names(cells), ports, strict=True))

    def session_samples(self, times: np.ndarray, logs: Mapping[str, np.ndarray]) -> SessionSamples:
        """:func:`session_samples` of this plant and model."""
        model = self.model if self.model is not None else spindle_plant_model()
        return session_samples(self.plant, model, times, logs)


def logged_names(load_cells: tuple[str, ...]) -> tuple[str, ...]:
    """The log names of :meth:`FreeSpindle.logged_ports` for these load cells, in order."""
    keys = {"left": "fl", "right": "fr"} if tuple(load_cells) == ("left", "right") else {}
    forces = [keys.get(name, f"f_{name}") for name in load_cells]
    return ("pose", *forces, "true_pose", *(f"t{k}" for k in forces), "state", "act")


def session_samples(
    plant: Any, model: TaskPlantModel, times: np.ndarray, logs: Mapping[str, np.ndarray]
) -> SessionSamples:
    """A free-part session's logged signals as the recording writer's samples.

    Parameters
    ----------
    plant
        The free-part plant (for where the velocities are in its state).
    model
        Its task plant model (the load cells, the compliant element's joint).
    times : numpy.ndarray, shape (n,)
        The sample times, s.
    logs
        Each of :func:`logged_names`' signals by its name, one row a sample, shape
        (≥ n, size); rows past ``n`` are dropped.

    Returns
    -------
    SessionSamples
        The load cells' forces in the model's order; the velocities those of the hand's
        joints and of the compliant element (0 for a rigid part).
    """
    from hds_pbd.demonstration.writer import SessionSamples

    n = len(times)
    names = logged_names(model.load_cells)
    sensed = names[1 : names.index("true_pose")]
    true = names[names.index("true_pose") + 1 : names.index("state")]

    def rows(name: str) -> np.ndarray:
        return np.asarray(logs[name])[:n]

    velocities = rows("state")[:, hand_velocity_indices(plant, model.slider)]
    if model.slider is None:  # a rigid part: vdelta is 0
        velocities = np.hstack([velocities, np.zeros((n, 1))])
    return SessionSamples(
        times=np.asarray(times),
        poses=rows("pose"),
        forces=np.hstack([rows(k) for k in sensed]),
        true_poses=rows("true_pose"),
        true_forces=np.hstack([rows(k) for k in true]),
        velocities=velocities,
        wrench=rows("act"),
    )


def AddFreePart(
    scenario: PlantScenario, builder: DiagramBuilder, model: TaskPlantModel
) -> FreeSpindle:
    """Add a task's free-part plant, its sensors and the true load-cell forces to ``builder``.

    Parameters
    ----------
    scenario
        A ``free_spindle`` plant scenario (validated by the caller): the hand, the physics
        and the sensors' noise.
    builder
        The diagram under construction.
    model
        The task's plant (``read_task_directory(DIR).plant_model()``, or
        :func:`~hds_pbd.plant.part_plant.spindle_plant_model`).

    Returns
    -------
    FreeSpindle
        The systems added: ``plant``, ``spindle_pose_sensor`` (the part's pose in the task
        frame), ``support_force_sensor`` and ``true_support_force`` (by those names in the
        diagram).
    """
    plant, scene_graph = MakeFreePartPlant(scenario, builder, model)
    pose_sensor, force_sensor = AddSpindleSensors(scenario, builder, plant, model)
    truth_force = builder.AddNamedSystem(
        "true_support_force",
        SupportForceSensor(
            plant,
            0.0,
            period=scenario.sensors.period,
            fixtures=model.load_cells,
            task_frame=model.task_frame,
        ),
    )
    builder.Connect(
        plant.get_reaction_forces_output_port(), truth_force.GetInputPort("reaction_forces")
    )
    hand = plant.GetModelInstanceByName(HAND_INSTANCE)
    return FreeSpindle(plant, scene_graph, pose_sensor, force_sensor, truth_force, hand, model)


def AddFreeSpindle(scenario: PlantScenario, builder: DiagramBuilder) -> FreeSpindle:
    """:func:`AddFreePart` of the spindle (:func:`~hds_pbd.plant.part_plant.spindle_plant_model`).

    Parameters
    ----------
    scenario
        A ``free_spindle`` plant scenario (validated by the caller).
    builder
        The diagram under construction.
    """
    return AddFreePart(scenario, builder, spindle_plant_model())


def hand_velocity_indices(plant: Any, slider: str | None = HAND_VELOCITY_JOINTS[3]) -> list[int]:
    """Where the :data:`HAND_VELOCITY_JOINTS`' velocities are in the plant's state.

    Parameters
    ----------
    plant
        The free-part plant.
    slider
        The compliant element's joint (:attr:`TaskPlantModel.slider`; the spindle's cap
        slider by default), ``None`` for a rigid part: then only the hand's three joints'
        indices (x, y, θ).
    """
    nq = plant.num_positions()
    names = [*HAND_VELOCITY_JOINTS[:3], *([slider] if slider is not None else [])]
    return [nq + plant.GetJointByName(name).velocity_start() for name in names]
