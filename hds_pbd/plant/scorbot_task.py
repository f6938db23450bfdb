"""The Scorbot holding a task's part: the arm's dimensions, the grasp and the task-plane IK.

A :class:`~hds_pbd.plant.part_plant.TaskPlantModel` says where the robot stands
(``robot_base``), the task plane's height, the fingers' gap and where the tool point holds
the part (``grasp_point``, ``grasp_yaw``). These functions turn that into what the
Scorbot's builders and controller use: the :class:`TaskDimensions` of the arm and layout,
the part frame in the tool frame, and the joint positions that put the part at a pose of
the task frame. For the spindle's own plant model they give the spindle's (the same
dimensions, :data:`~hds_pbd.plant.kinematics.X_TOOL_SPINDLE`, the same IK).
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.kinematics import X_TOOL_SPINDLE, solve_spindle_ik
from hds_pbd.plant.part_plant import TaskPlantModel

__all__ = ["part_in_tool", "solve_part_ik", "task_dimensions", "task_to_world"]


def task_dimensions(model: TaskPlantModel, dims: TaskDimensions = DIMENSIONS) -> TaskDimensions:
    """``dims`` with the arm's finger gap, the robot base and the task plane of ``model``.

    Returns ``dims`` itself where they agree (the spindle's plant model: the shipped
    Scorbot file stays in use).
    """
    (bx, by), byaw = model.robot_base
    layout = dc.replace(
        dims.layout,
        spindle_height=float(model.plane_height),
        robot_base_xy=(float(bx), float(by)),
        robot_base_yaw=float(byaw),
    )
    scorbot = dc.replace(dims.scorbot, finger_gap=float(model.finger_gap))
    out = dc.replace(dims, layout=layout, scorbot=scorbot)
    return dims if out == dims else out


def part_in_tool(model: TaskPlantModel) -> np.ndarray:
    """X_TP: the part frame P in the tool frame T when held, homogeneous (4, 4), m.

    The grasp frame G (at ``grasp_point`` in the part frame, turned by ``grasp_yaw``) sits
    on the tool as the spindle frame does (:data:`X_TOOL_SPINDLE`): X_TP = X_TG · X_PG⁻¹.
    """
    (gx, gy), yaw = model.grasp_point, float(model.grasp_yaw)
    if (gx, gy, yaw) == (0.0, 0.0, 0.0):
        return X_TOOL_SPINDLE.copy()
    c, s = math.cos(yaw), math.sin(yaw)
    X_PG = np.array([[c, -s, 0.0, gx], [s, c, 0.0, gy], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
    return X_TOOL_SPINDLE @ np.linalg.inv(X_PG)


def task_to_world(model: TaskPlantModel, pose: np.ndarray) -> np.ndarray:
    """(x m, y m, θ rad) of the part frame in world from a task-frame pose (≥ 3,)."""
    x, y, theta = (float(v) for v in np.asarray(pose, dtype=float)[:3])
    ox, oy = model.origin
    yaw = float(model.yaw)
    if yaw == 0.0 and (ox, oy) == (0.0, 0.0):
        return np.array([x, y, theta])
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([ox + c * x - s * y, oy + s * x + c * y, theta + yaw])


def solve_part_ik(
    model: TaskPlantModel, pose: np.ndarray, dims: TaskDimensions = DIMENSIONS
) -> np.ndarray:
    """Scorbot joint positions (5,), rad, that put the held part at a task-frame pose.

    Parameters
    ----------
    model
        The task's plant model (grasp, task frame).
    pose : numpy.ndarray, shape (≥ 3,)
        (x m, y m, θ rad) of the part frame in the task frame.
    dims
        The arm and layout (:func:`task_dimensions` of ``model``).

    Raises
    ------
    hds_pbd.plant.kinematics.ScorbotReachError
        Out of reach or beyond a joint limit (the message names the grasp frame's pose).
    """
    x, y, theta = task_to_world(model, pose)
    (gx, gy), yaw = model.grasp_point, float(model.grasp_yaw)
    if (gx, gy, yaw) == (0.0, 0.0, 0.0):
        return solve_spindle_ik(x, y, theta, dims)
    c, s = math.cos(theta), math.sin(theta)
    return solve_spindle_ik(x + c * gx - s * gy, y + s * gx + c * gy, theta + yaw, dims)
