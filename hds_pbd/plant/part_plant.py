"""What a plant of a planar task is built from: its model files and the names in them.

A :class:`TaskPlantModel` is what the plant builders (:mod:`hds_pbd.plant.builders`) and
the sensors need to know of a task: the model files to parse, the part body (its frame is
the part frame), the compliant element's joint and spring, the fixtures on load cells, the
task frame in world and the start pose. :func:`spindle_plant_model` is the spindle's
(the shipped ``models/spindle.sdf`` and ``models/supports.sdf``); :func:`task_plant_model`
is that of any task model whose files :mod:`hds_pbd.plant.task_sdf` wrote.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.task_sdf import (
    FIXTURES_FILE,
    part_body_name,
    part_model_file,
    slider_name,
)
from hds_pbd.task_model import AssemblyTask

__all__ = ["TaskPlantModel", "spindle_plant_model", "task_plant_model"]


@dataclass(frozen=True)
class TaskPlantModel:
    """The models of a task's plant and the names the builders and sensors look up.

    Attributes
    ----------
    name
        The task's name.
    sources
        What to parse, in order: ``("url", "package://...")``, ``("file", path)`` or
        ``("sdf", text)``.
    part_body
        The part body; its frame is the part frame.
    slider
        The compliant element's prismatic joint (its position is δ), ``None`` for a rigid
        part.
    spring
        (stiffness N/m, preload m) of the element's spring (force stiffness·(δ + preload)),
        ``None`` for none.
    load_cells
        The fixtures standing on load cells, in the order of the force readings; each is
        welded to the world by ``<fixture>_support_weld``.
    origin, yaw
        The task frame in world: origin (m) and yaw (rad) in the horizontal plane.
    plane_height
        z of the task plane in world, m.
    start_pose
        (x m, y m, θ rad, δ m) of the part frame in the task frame at t = 0.
    grasp_point, grasp_yaw
        Where the robot's tool point holds the part, in the part frame (m), and the turn
        of the tool's y axis from the part's x axis (rad).
    finger_gap
        The gripper's clear distance between the fingers when holding the part, m.
    robot_base
        ((x m, y m), yaw rad) of the robot base in world, on the table.
    friction_scale
        A factor on every Coulomb friction coefficient of the part and the fixtures, 1
        (a perturbation of the task's world; 1 for the model as written).
    """

    name: str
    sources: tuple[tuple[str, str], ...]
    part_body: str
    slider: str | None
    spring: tuple[float, float] | None
    load_cells: tuple[str, ...]
    origin: tuple[float, float]
    yaw: float
    plane_height: float
    start_pose: tuple[float, float, float, float]
    grasp_point: tuple[float, float] = (0.0, 0.0)
    grasp_yaw: float = 0.0
    finger_gap: float = 0.030
    robot_base: tuple[tuple[float, float], float] = ((0.0, -0.50), 1.5707963267948966)
    friction_scale: float = 1.0

    @property
    def task_frame(self) -> tuple[float, float, float]:
        """(x m, y m, yaw rad) of the task frame in world."""
        return (self.origin[0], self.origin[1], self.yaw)


def spindle_plant_model(dims: TaskDimensions = DIMENSIONS) -> TaskPlantModel:
    """The spindle task's plant: the shipped model files (for other dimensions, the text
    generated from them), ``spindle_tube``, ``spindle_cap_slider`` and its spring, the
    ``left`` and ``right`` supports on load cells."""
    from hds_pbd.plant.model_files import MODEL_GENERATORS, MODEL_URLS  # imports pydrake

    sources: tuple[tuple[str, str], ...]
    if dims == DIMENSIONS:
        sources = (("url", MODEL_URLS["spindle"]), ("url", MODEL_URLS["supports"]))
    else:
        sources = tuple(("sdf", MODEL_GENERATORS[k](dims)) for k in ("spindle", "supports"))
    sp = dims.spindle
    start = dims.start_pose
    return TaskPlantModel(
        name="spindle",
        sources=sources,
        part_body="spindle_tube",
        slider="spindle_cap_slider",
        spring=(sp.spring_stiffness, sp.spring_preload),
        load_cells=("left", "right"),
        origin=(0.0, 0.0),
        yaw=0.0,
        plane_height=dims.layout.spindle_height,
        start_pose=(float(start[0]), float(start[1]), float(start[2]), float(start[3])),
        finger_gap=float(dims.scorbot.finger_gap),
        robot_base=(
            (float(dims.layout.robot_base_xy[0]), float(dims.layout.robot_base_xy[1])),
            float(dims.layout.robot_base_yaw),
        ),
    )


def task_plant_model(task: AssemblyTask, models: str | Path) -> TaskPlantModel:
    """The plant of ``task`` from its model files in the directory ``models``
    (:func:`~hds_pbd.plant.task_sdf.write_task_model_files` wrote them)."""
    models = Path(models)
    c = task.part.compliance
    ws = task.workspace
    return TaskPlantModel(
        name=task.name,
        sources=(
            ("file", str(models / part_model_file(task))),
            ("file", str(models / FIXTURES_FILE)),
        ),
        part_body=part_body_name(task),
        slider=slider_name(task),
        spring=(c.stiffness, c.preload) if c is not None else None,
        load_cells=tuple(f.name for f in task.fixtures if f.load_cell),
        origin=(float(ws.origin[0]), float(ws.origin[1])),
        yaw=float(ws.yaw),
        plane_height=float(ws.plane_height),
        start_pose=tuple(float(v) for v in task.start),  # type: ignore[arg-type]
        grasp_point=(float(task.grasp.point[0]), float(task.grasp.point[1])),
        grasp_yaw=float(task.grasp.yaw),
        finger_gap=float(task.grasp.finger_gap),
        robot_base=(
            (float(ws.robot_base_xy[0]), float(ws.robot_base_xy[1])),
            float(ws.robot_base_yaw),
        ),
    )
