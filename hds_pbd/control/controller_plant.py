"""The controller's own model of the arm: the Scorbot with the grasped spindle as a payload.

Built from the same model file as the simulated plant, with no scene graph (no contact) and
no supports. The spindle is one rigid payload welded to the tool frame (its cap at δ = 0), so
that the gravity compensation includes its weight. Frame ``spindle`` is the spindle frame S.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.kinematics import X_TOOL_SPINDLE, world_from_base
from hds_pbd.plant.model_files import MODEL_GENERATORS, MODEL_URLS, MakeParser
from hds_pbd.plant.part_plant import TaskPlantModel
from hds_pbd.plant.scorbot_task import part_in_tool, task_dimensions

__all__ = [
    "CONTROLLER_ARM",
    "MakeScorbotControllerPlant",
    "effort_limits",
    "part_payload_inertia",
    "spindle_payload_inertia",
]

CONTROLLER_ARM = "scorbot_er7"
"""Model instance name of the arm in the controller plant (as in the simulated plant)."""


def spindle_payload_inertia(dims: TaskDimensions = DIMENSIONS) -> SpatialInertia:
    """Tube and cap (δ = 0) as one rigid body, about the spindle frame origin So, in S.

    Each part is a solid cylinder along x_S, as in the spindle model file.
    """
    sp = dims.spindle
    total = None
    for mass, length, x in (
        (sp.tube_mass, sp.tube_length, sp.tube_center_x),
        (sp.cap_mass, sp.cap_length, sp.cap_center_x(0.0)),
    ):
        M_Pcm = SpatialInertia.SolidCylinderWithMass(mass, sp.radius, length, [1.0, 0.0, 0.0])
        M_So = M_Pcm.Shift([-x, 0.0, 0.0])
        if total is None:
            total = M_So
        else:
            total += M_So
    return total


def part_payload_inertia(model: TaskPlantModel) -> SpatialInertia:
    """A task's part (with its compliant element at δ = 0) as one rigid body, about the part
    frame's origin, in the part frame: read from the part's own model file."""
    scratch = MultibodyPlant(time_step=0.0)
    parser = MakeParser(scratch)
    kind, value = model.sources[0]
    if kind == "url":
        parser.AddModels(url=value)
    elif kind == "file":
        parser.AddModels(value)
    else:
        parser.AddModelsFromString(value, "sdf")
    body = scratch.GetBodyByName(model.part_body)
    bodies = [body]
    if model.slider is not None:
        bodies.append(scratch.GetJointByName(model.slider).child_body())
    scratch.Finalize()
    context = scratch.CreateDefaultContext()
    total = None
    for b in bodies:
        X_PB = scratch.CalcRelativeTransform(context, body.body_frame(), b.body_frame())
        M_BBo_B = b.CalcSpatialInertiaInBodyFrame(context)
        M_BPo_P = M_BBo_B.ReExpress(X_PB.rotation()).Shift(-X_PB.translation())
        total = M_BPo_P if total is None else total + M_BPo_P
    return total


def MakeScorbotControllerPlant(
    dims: TaskDimensions = DIMENSIONS, task: TaskPlantModel | None = None
) -> MultibodyPlant:
    """A continuous, contact-free plant of the arm holding the spindle, finalized.

    Parameters
    ----------
    dims
        The arm (and the spindle, the payload by default).
    task
        A task's plant model: its part is the payload, held at its grasp
        (:func:`~hds_pbd.plant.scorbot_task.part_in_tool`), and ``dims``' layout is the
        task's (:func:`~hds_pbd.plant.scorbot_task.task_dimensions`); frame ``spindle``
        is then the part frame. Default: the spindle.

    Returns
    -------
    MultibodyPlant
        5 positions, 5 velocities (the Scorbot's joints, base to roll); bodies of the arm
        plus ``spindle_payload``; frame ``spindle`` = the spindle frame S.
    """
    if task is not None:
        dims = task_dimensions(task, dims)
    plant = MultibodyPlant(time_step=0.0)
    parser = MakeParser(plant)
    if dims == DIMENSIONS:
        (arm,) = parser.AddModels(url=MODEL_URLS["scorbot"])
    else:
        (arm,) = parser.AddModelsFromString(MODEL_GENERATORS["scorbot"](dims), "sdf")
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName("pedestal", arm),
        RigidTransform(world_from_base(dims)),
    )
    tool = plant.GetFrameByName("tool", arm)
    if task is None:
        X_TS = RigidTransform(X_TOOL_SPINDLE)
        inertia = spindle_payload_inertia(dims)
    else:
        X_TS = RigidTransform(part_in_tool(task))
        inertia = part_payload_inertia(task)
    payload = plant.AddRigidBody("spindle_payload", arm, inertia)
    plant.WeldFrames(tool, payload.body_frame(), X_TS)
    plant.AddFrame(FixedOffsetFrame("spindle", payload.body_frame(), RigidTransform()))
    plant.Finalize()
    if plant.num_positions() != 5 or plant.num_velocities() != 5:
        raise RuntimeError(
            f"controller plant has {plant.num_positions()} positions, expected the 5 joints"
        )
    return plant


def effort_limits(plant: MultibodyPlant) -> np.ndarray:
    """Effort limits of the arm's actuators, in joint order, shape (5,), N·m."""
    limits = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        limits[actuator.joint().velocity_start()] = actuator.effort_limit()
    return limits
