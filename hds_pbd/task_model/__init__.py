"""The task model file: a planar assembly described completely, loaded and checked.

A task model (``models/<task>/task_model.yaml``, format in ``docs/task_model.md``) holds
the moving part as a polygon in its own frame (optionally with an axial compliant element,
as the spindle's cap), the fixtures as polygons in the task plane, their materials, where
the task sits in the robot's workspace, the grasp, the start pose, the goal and the sensor
noise. :func:`load_task_model` reads one with the package's bounded YAML reader and checks
it; every error names the file, the key, its line and the value.

Not to be confused with :class:`hds_pbd.task.TaskModel`, the planner's graph of contact
states (``task.yaml``), which is one of the things built from a task model.

Names. Every vertex and edge has a name, unique in the task: the file's, or generated as
``<object>.v<k>`` (vertex) and ``<object>.e<k>`` (edge from vertex k to vertex k + 1),
``<object>`` the part's or the fixture's name and ``k`` the 1-based position in the
outline. A name in the file is letters, digits and ``_`` only, so a generated name (with
its ``.``) never equals one from the file.

All lengths are in metres, angles in radians, masses in kilograms.
"""

from hds_pbd.task_model.loader import (
    FORMAT_VERSION,
    bundled_task_model_path,
    load_task_model,
    model_error,
    parse_task_model,
)
from hds_pbd.task_model.model import (
    AssemblyTask,
    Compliance,
    Edge,
    Fixture,
    Goal,
    Grasp,
    Material,
    MonitorTuning,
    Part,
    Piece,
    Region,
    Sensors,
    Vertex,
    Workspace,
)
from hds_pbd.task_model.polygons import polygon_area
from hds_pbd.yaml_reader import NAME_PATTERN

__all__ = [
    "FORMAT_VERSION",
    "NAME_PATTERN",
    "AssemblyTask",
    "Compliance",
    "Edge",
    "Fixture",
    "Goal",
    "Grasp",
    "Material",
    "MonitorTuning",
    "Part",
    "Piece",
    "Region",
    "Sensors",
    "Vertex",
    "Workspace",
    "bundled_task_model_path",
    "load_task_model",
    "model_error",
    "parse_task_model",
    "polygon_area",
]
