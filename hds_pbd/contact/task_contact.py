"""A built task's contact layer: its geometry and formation catalogue, read from its files.

What the geometric Process Monitor (:class:`hds_pbd.contact.monitors.GeometricMonitor`)
and the ground-truth labeller (:class:`hds_pbd.contact.labelling.FormationLabeller`) are
built from, for any task directory that ``hds-pbd task build`` wrote::

    contact = load_task_contact("build/peg")
    monitor = make_monitor("geometric", noise, geometry=contact.geometry,
                           catalogue=contact.catalogue)

A task directory may also hold its own learned monitor (``hds-pbd task train-monitor DIR``
writes ``DIR/monitor/weights.npz``, :func:`task_monitor_weights`);
:func:`monitor_kind` and :func:`make_task_monitor` read it for ``--monitor learned``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hds_pbd.contact.formations import FormationCatalogue, catalogue_from_json
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, ContactMonitor
from hds_pbd.contact.task_build import read_task_directory
from hds_pbd.errors import InputError
from hds_pbd.recording import LOAD_CELLS_KEY, SPINDLE_LOAD_CELLS, Recording
from hds_pbd.safeio import read_bounded, read_text
from hds_pbd.task_model import load_task_model

__all__ = [
    "TASK_MONITOR_DIR",
    "TASK_MONITOR_RECORD",
    "TASK_MONITOR_WEIGHTS",
    "TaskContact",
    "check_recording_task",
    "formations_sha256",
    "learned_monitor_problem",
    "load_catalogue",
    "load_task_contact",
    "make_task_monitor",
    "monitor_kind",
    "task_monitor_weights",
]

TASK_MONITOR_DIR = "monitor"
"""The directory of a task directory's learned monitor (``hds-pbd task train-monitor``)."""

TASK_MONITOR_WEIGHTS = "weights.npz"
"""Its weights (:meth:`hds_pbd.contact.learned.LearnedMonitor.save`)."""

TASK_MONITOR_RECORD = "training.json"
"""What it was trained on: sketches, seeds, counts, validation figures."""


def task_monitor_weights(directory: str | Path) -> Path:
    """The learned monitor's weights in a task directory: ``DIR/monitor/weights.npz``."""
    return Path(directory) / TASK_MONITOR_DIR / TASK_MONITOR_WEIGHTS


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
    directory
        The task directory it was read from (``None``: made in memory), where its learned
        monitor's weights are (:func:`task_monitor_weights`).
    """

    geometry: TaskGeometry
    catalogue: FormationCatalogue
    directory: Path | None = None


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
    return TaskContact(geometry=geometry, catalogue=catalogue, directory=Path(directory))


def formations_sha256(directory: str | Path) -> str:
    """The SHA-256 of a task directory's ``formations.json`` (what a trained learned
    monitor's outputs mean: ``monitor/training.json`` records it)."""
    found = read_task_directory(directory)
    return hashlib.sha256(read_bounded(found.files["formations"], "catalogue")).hexdigest()


def learned_monitor_problem(contact: TaskContact, field: str = "--monitor") -> InputError | None:
    """Why a task directory's learned monitor cannot be read, or ``None`` when it can.

    It can when the directory holds the weights (:func:`task_monitor_weights`) and their
    record (:data:`TASK_MONITOR_RECORD`) names the SHA-256 of the directory's current
    ``formations.json``: a directory built again since the training (ids are numbered
    afresh by every build) needs training again.

    Returns
    -------
    InputError or None
        Naming the weights or the record file, ``field`` and ``"learned"``, and the command
        that trains them (``hds-pbd task train-monitor DIR``).
    """
    name = contact.geometry.task.name
    where = "DIR" if contact.directory is None else str(contact.directory)
    train = f"`hds-pbd task train-monitor {where}`"
    if contact.directory is None:
        return InputError(
            f"no learned monitor is trained for the {name} task (--task DIR): train it "
            f"with {train}, or use the geometric monitor",
            field=field,
            value="learned",
        )
    weights = task_monitor_weights(contact.directory)
    if not weights.is_file():
        return InputError(
            f"no learned monitor is trained for the {name} task (--task DIR): train it "
            f"with {train}, or use the geometric monitor, the default then",
            source=str(weights),
            field=field,
            value="learned",
        )
    record = weights.parent / TASK_MONITOR_RECORD
    try:
        trained_on = json.loads(read_text(str(record), "training record")).get("formations_sha256")
    except (InputError, json.JSONDecodeError, AttributeError):
        trained_on = None
    if trained_on != formations_sha256(contact.directory):
        return InputError(
            "the learned monitor was trained on another build of the task's formations "
            f"(or its record is missing): train it again with {train}",
            source=str(record),
            field=field,
            value="learned",
        )
    return None


def monitor_kind(kind: str | None, contact: TaskContact | None, field: str = "--monitor") -> str:
    """The monitor to run: ``kind``, or the default where it is ``None``.

    Without a task directory (``contact`` ``None``) the default is :data:`DEFAULT_MONITOR`
    (the bundled spindle's shipped weights). With one, the learned monitor where the
    directory holds its trained weights for its current formations
    (:func:`learned_monitor_problem`; on the peg's held-out demonstrations it read 0.98 of
    the samples right to the geometric monitor's 0.91, ``docs/results/peg_monitor.md``),
    else the geometric monitor; ``"learned"`` asked for where it cannot be read is refused.

    Raises
    ------
    InputError
        For ``"learned"`` with a task directory whose weights are missing or were trained on
        another build: naming the file, ``field`` and the value, and the command that
        trains them.
    """
    if contact is None:
        return kind or DEFAULT_MONITOR
    if kind == "geometric":
        return kind
    problem = learned_monitor_problem(contact, field)
    if kind is None:
        return "geometric" if problem else "learned"
    if kind == "learned" and problem is not None:
        raise problem
    return kind


def make_task_monitor(
    kind: str, noise: Mapping[str, Any] | None, contact: TaskContact | None
) -> ContactMonitor:
    """``make_monitor(kind, noise)`` of the bundled spindle (``contact`` ``None``) or of a
    built task (its geometry and catalogue, and for ``"learned"`` the weights its directory
    holds; ``kind`` as :func:`monitor_kind` left it)."""
    from hds_pbd.contact.monitors import make_monitor

    if contact is None:
        return make_monitor(kind, noise)
    options: dict[str, Any] = {"geometry": contact.geometry, "catalogue": contact.catalogue}
    if kind == "learned" and contact.directory is not None:
        options["path"] = task_monitor_weights(contact.directory)
    return make_monitor(kind, noise, **options)


def check_recording_task(recording: Recording, contact: TaskContact | None) -> None:
    """Check that a recording is of the task monitored: its header's load cells (and, with
    a task directory, its ``task``) are the task's.

    Raises
    ------
    InputError
        Naming the recording's file, the header key and its value.
    """
    header = recording.header
    if contact is None:
        if tuple(recording.load_cells) != SPINDLE_LOAD_CELLS:
            raise InputError(
                f"a recording of task {header.get('task')!r} (load cells "
                f"{', '.join(recording.load_cells)}): give --task DIR of its built task",
                source=recording.source,
                field=f"header.{LOAD_CELLS_KEY}",
                value=list(recording.load_cells),
            )
        return
    name = contact.geometry.task.name
    if "task" in header and header["task"] != name:
        raise InputError(
            f"a recording of another task than the {name} task of --task DIR",
            source=recording.source,
            field="header.task",
            value=header["task"],
        )
    cells = tuple(contact.geometry.load_cells)
    if tuple(recording.load_cells) != cells:
        raise InputError(
            f"the recording's load cells are not the {name} task's ({', '.join(cells)})",
            source=recording.source,
            field=f"header.{LOAD_CELLS_KEY}",
            value=list(recording.load_cells),
        )
