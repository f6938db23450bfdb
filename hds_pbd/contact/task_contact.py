"""A built task's contact layer: its geometry and formation catalogue, read from its files.

What the geometric Process Monitor (:class:`hds_pbd.contact.monitors.GeometricMonitor`)
and the ground-truth labeller (:class:`hds_pbd.contact.labelling.FormationLabeller`) are
built from, for any task directory that ``hds-pbd task build`` wrote::

    contact = load_task_contact("build/peg")
    monitor = make_monitor("geometric", noise, geometry=contact.geometry,
                           catalogue=contact.catalogue)
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from hds_pbd.contact.formations import FormationCatalogue, catalogue_from_json
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.task_build import read_task_directory
from hds_pbd.errors import InputError
from hds_pbd.safeio import read_text
from hds_pbd.task_model import load_task_model

__all__ = ["TaskContact", "load_catalogue", "load_task_contact"]


def load_catalogue(path: str | Path) -> FormationCatalogue:
    """The formation catalogue in a ``formations.json`` file.

    Raises
    ------
    InputError
        When the file is missing, is no JSON, or is no catalogue: naming the file (and the
        line, for bad JSON).
    """
    source = str(path)
    text = read_text(source, "formation catalogue")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"line {e.lineno}: not JSON ({e.msg})", source=source) from None
    try:
        return catalogue_from_json(data)
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise InputError(
            f"not a formation catalogue (hds-pbd task build writes one): {type(e).__name__} {e}",
            source=source,
        ) from None


@dataclass(frozen=True)
class TaskContact:
    """A task's contact geometry and its formation catalogue.

    Attributes
    ----------
    geometry
        Built from the task directory's copy of its model file.
    catalogue
        The directory's ``formations.json``.
    """

    geometry: TaskGeometry
    catalogue: FormationCatalogue


def load_task_contact(directory: str | Path) -> TaskContact:
    """The geometry and the catalogue of a task directory (``hds-pbd task build``).

    Raises
    ------
    InputError
        As :func:`~hds_pbd.contact.task_build.read_task_directory` and
        :func:`load_catalogue`, and when the catalogue names a primitive the model does
        not have.
    """
    found = read_task_directory(directory)
    geometry = TaskGeometry(load_task_model(found.model))
    catalogue = load_catalogue(found.files["formations"])
    for f in catalogue.formations:
        for m in f.members or (f.primitives,):
            for label in m:
                if label not in geometry.index:
                    raise InputError(
                        f"formation {f.id}: primitive {label!r} is not one of the "
                        f"{geometry.task.name} task's: build the directory again",
                        source=str(found.files["formations"]),
                    )
    return TaskContact(geometry=geometry, catalogue=catalogue)
