"""What a session on a built task's free part is made of: the one reading of a task
directory (``hds-pbd task build``) that the simulated demonstrator and teleoperation share.

:func:`load_task_setting` reads the directory's plant model (its free part and load cells),
its contact geometry and formation catalogue (the truth's labeller), its start pose, its
sensor noise and the header entry its recordings carry (``task_model``).
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
from pathlib import Path
from typing import Any

from hds_pbd.errors import InputError
from hds_pbd.tolerances import SENSOR_PERIOD_S

__all__ = ["TaskSetting", "load_task_setting"]


@dc.dataclass(frozen=True)
class TaskSetting:
    """A built task, as a free-part session needs it.

    Attributes
    ----------
    directory
        The task directory, as given.
    name
        The task model's name.
    plant
        Its :class:`~hds_pbd.plant.part_plant.TaskPlantModel` (for
        :func:`~hds_pbd.demonstration.free_spindle.AddFreePart`).
    contact
        Its :class:`~hds_pbd.contact.task_contact.TaskContact` (geometry and catalogue).
    start
        The start pose (x m, y m, θ rad, δ m).
    noise
        ``{"pose_std": [x m, y m, θ rad, δ m], "force_std": N}``: the model's ``sensors``.
    header
        The recordings' ``task_model`` header entry: the model's SHA-256, start and goal
        poses.
    """

    directory: str
    name: str
    plant: Any  # hds_pbd.plant.part_plant.TaskPlantModel
    contact: Any  # hds_pbd.contact.task_contact.TaskContact
    start: tuple[float, float, float, float]
    noise: dict[str, Any]
    header: dict[str, Any]

    @property
    def load_cells(self) -> tuple[str, ...]:
        """The fixtures on load cells, in the order of the force readings."""
        return tuple(self.contact.geometry.load_cells)


def load_task_setting(directory: str | Path) -> TaskSetting:
    """Read a built task directory for a free-part session.

    Parameters
    ----------
    directory
        What ``hds-pbd task build`` wrote.

    Raises
    ------
    InputError
        When ``directory`` is no built task (naming it, or its file, key and value), or
        its model's sensors are not sampled every 1 ms (the free-part sessions' period).
    """
    from hds_pbd.contact.task_build import read_task_directory
    from hds_pbd.contact.task_contact import load_task_contact

    try:
        found = read_task_directory(directory)
    except InputError as e:
        if e.source is not None:
            raise
        # Not a directory: name it in full, as a file is named.
        raise InputError(e.message, source=str(directory)) from None
    contact = load_task_contact(directory)
    task = contact.geometry.task
    sensors = task.sensors
    if abs(sensors.period - SENSOR_PERIOD_S) > 1e-12:
        raise InputError(
            f"the free-part sessions sample their sensors every {SENSOR_PERIOD_S:g} s",
            source=str(found.model),
            field="sensors.period",
            value=sensors.period,
        )
    start = tuple(float(v) for v in task.start)
    return TaskSetting(
        directory=str(directory),
        name=task.name,
        plant=found.plant_model(),
        contact=contact,
        start=start,  # type: ignore[arg-type]
        noise={"pose_std": [float(v) for v in sensors.pose_std], "force_std": sensors.force_std},
        header={
            "model_sha256": hashlib.sha256(Path(found.model).read_bytes()).hexdigest(),
            "start_pose": list(start),
            "goal_pose": [float(v) for v in task.goal.pose],
        },
    )
