"""A task directory built from a task model file: formations, planner task, contact sheet,
the plant's models.

:func:`build_task` reads a task model (``docs/task_model.md``), enumerates its contact
formations (:func:`hds_pbd.contact.formations.enumerate_formations`) and writes into one
directory:

================  ======================================================================
file              what
================  ======================================================================
formations.json   the formation catalogue: every formation's id, label, primitives, dof,
                  witness pose; the events between neighbours
task.yaml         the planner's task (:func:`hds_pbd.task.load_task`): the formations as
                  states with their dof, start 2 (no contact), goal 1, the events
formations.png    the contact sheet: every formation drawn at its witness
task_model.yaml   a copy of the model file, byte for byte
models/           the SDFormat models of the part and the fixtures, and the meshes of
                  the pieces that are no box (:mod:`hds_pbd.plant.task_sdf`)
build.json        what was built from what: the model file (its path and SHA-256), the
                  seed and sampling, the counts, the files
================  ======================================================================

The build is deterministic: the same model, seed and sampling give the same bytes in every
file. :func:`read_task_directory` finds the model of a built directory again (the copy,
checked against the hash), and :meth:`TaskDirectory.plant_model` the plant's models
(:class:`~hds_pbd.plant.part_plant.TaskPlantModel`).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from hds_pbd import __version__
from hds_pbd.contact.formations import (
    FormationCatalogue,
    catalogue_to_json,
    enumerate_formations,
    with_neighbour_events,
)
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.sheet import write_contact_sheet
from hds_pbd.errors import InputError
from hds_pbd.plant.part_plant import TaskPlantModel, task_plant_model
from hds_pbd.plant.task_sdf import task_model_files
from hds_pbd.safeio import (
    atomic_path,
    atomic_write,
    load_yaml,
    read_bounded,
    read_text,
    write_text_atomic,
)
from hds_pbd.task import task_to_dict
from hds_pbd.task_model import AssemblyTask, load_task_model, parse_task_model

__all__ = [
    "BUILD_FILE",
    "BUILD_FORMAT",
    "DEFAULT_SEEDS",
    "TaskBuild",
    "TaskDirectory",
    "build_task",
    "read_task_directory",
]

BUILD_FORMAT = 1
"""The format of ``build.json`` written and read here."""

BUILD_FILE = "build.json"
"""The metadata file of a task directory."""

FILES = {
    "formations": "formations.json",
    "task": "task.yaml",
    "sheet": "formations.png",
    "model": "task_model.yaml",
}
"""The files of a task directory besides :data:`BUILD_FILE`, by role."""

DEFAULT_SEEDS = 3000
"""Seed poses per primitive of a build (``--seeds``)."""

MODELS_DIR = "models"
"""The directory of the plant's model files in a task directory."""


@dataclass(frozen=True)
class TaskBuild:
    """What :func:`build_task` made.

    Attributes
    ----------
    directory
        The task directory.
    task
        The task model it was built from.
    catalogue
        The formations written.
    seconds
        Wall time of the build, s (not written anywhere: the files do not depend on it).
    """

    directory: Path
    task: AssemblyTask
    catalogue: FormationCatalogue
    seconds: float

    def summary(self) -> str:
        """Counts (formations by dof, events, goal members) and the time, one line each."""
        cat = self.catalogue
        by_dof: dict[int, int] = {}
        for f in cat.formations:
            by_dof[f.dof] = by_dof.get(f.dof, 0) + 1
        dofs = ", ".join(f"{n} with dof {d}" for d, n in sorted(by_dof.items()))
        goal = cat.formations[0]
        members = len(goal.members) if goal.label == "seated" else 0
        return "\n".join(
            [
                f"{len(cat.formations)} formations ({dofs}), {len(cat.events)} feasible events",
                f"goal: formation 1 ({members} member formation{'s' * (members != 1)}, "
                f"{goal.label}: {'+'.join(goal.primitives)})",
                f"wrote {self.directory}/ "
                f"({', '.join([BUILD_FILE, *FILES.values(), MODELS_DIR + '/'])}) "
                f"in {self.seconds:.1f} s",
            ]
        )


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def build_task(
    model: str | Path,
    out: str | Path,
    *,
    seed: int = 0,
    n_seeds: int = DEFAULT_SEEDS,
    neighbour_events: bool = False,
    progress: Callable[[str], None] | None = None,
) -> TaskBuild:
    """Build the task directory ``out`` from the task model file ``model``.

    Parameters
    ----------
    model
        The task model file (``docs/task_model.md``).
    out
        The directory to write (created if missing; its files are replaced whole).
    seed
        Random seed of the enumeration: the same seed gives the same files.
    n_seeds
        Seed poses per primitive (more finds more of the rarer formations, slower).
    neighbour_events
        Also an event between every two formations one primitive apart
        (:func:`~hds_pbd.contact.formations.with_neighbour_events`), not only those the
        sampling saw.
    progress
        Called with a status line now and then (how the formation count grows).

    Returns
    -------
    TaskBuild
        What was built.

    Raises
    ------
    InputError
        On a model file that does not load, or whose goal pose is no valid contact
        formation: naming the file, the line, the key and the value.
    """
    t0 = time.perf_counter()
    source = str(model)
    task = parse_task_model(read_text(source, "task model"), source)
    data = read_bounded(source, "task model")
    geometry = TaskGeometry(task)
    models = task_model_files(task)  # refuses a model that makes no plant, before sampling
    if progress:
        progress(
            f"{task.name}: {len(geometry.primitives)} primitives, {n_seeds} seed poses each, "
            f"seed {seed}"
        )
    catalogue = enumerate_formations(geometry, n_seeds=n_seeds, seed=seed, progress=progress)
    if neighbour_events:
        catalogue = with_neighbour_events(catalogue)
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    paths = {role: directory / name for role, name in FILES.items()}
    write_text_atomic(
        paths["formations"], json.dumps(catalogue_to_json(catalogue), indent=1) + "\n"
    )
    model_path = Path(source).resolve()
    header = (
        f"# The {task.name} task's contact formations, built by `hds-pbd task build` from\n"
        f"# {model_path.name} (see build.json); do not edit.\n"
        "# Feasible events: neighbouring formations (one primitive added or removed).\n"
    )
    body = yaml.safe_dump(
        dict(task_to_dict(catalogue.to_task()), name=task.name),
        sort_keys=False,
        default_flow_style=None,
        width=100,
    )
    write_text_atomic(paths["task"], header + body)
    with atomic_path(paths["sheet"]) as tmp:
        write_contact_sheet(catalogue, tmp, geometry)
    with atomic_write(paths["model"], mode="wb") as f:
        f.write(data)
    (directory / MODELS_DIR).mkdir(exist_ok=True)
    for stale in sorted((directory / MODELS_DIR).iterdir()):
        if stale.is_file() and stale.name not in models:  # from an earlier build
            stale.unlink()
    for name, text in models.items():
        write_text_atomic(directory / MODELS_DIR / name, text)
    meta = {
        "format": BUILD_FORMAT,
        "task": task.name,
        "model": str(model_path),
        "model_sha256": _sha256(data),
        "seed": seed,
        "seeds_per_primitive": n_seeds,
        "neighbour_events": neighbour_events,
        "formations": len(catalogue.formations),
        "events": len(catalogue.events),
        "goal_members": ["+".join(m) for m in catalogue.formations[0].members],
        "files": dict(FILES),
        "models": [f"{MODELS_DIR}/{name}" for name in models],
        "hds_pbd": __version__,
    }
    write_text_atomic(directory / BUILD_FILE, json.dumps(meta, indent=1) + "\n")
    return TaskBuild(
        directory=directory, task=task, catalogue=catalogue, seconds=time.perf_counter() - t0
    )


@dataclass(frozen=True)
class TaskDirectory:
    """A built task directory, as :func:`read_task_directory` found it.

    Attributes
    ----------
    directory
        The directory.
    model
        The task model file to read: the copy in the directory.
    source
        The model file it was built from (it may have moved or changed since).
    seed, seeds_per_primitive
        How it was sampled.
    files
        Every file by role (``formations``, ``task``, ``sheet``, ``model``), full paths.
    models
        The plant's model files (``models/...``), full paths; empty for a directory built
        before they were written.
    """

    directory: Path
    model: Path
    source: str
    seed: int
    seeds_per_primitive: int
    files: dict[str, Path]
    models: tuple[Path, ...] = ()

    def plant_model(self) -> TaskPlantModel:
        """The plant of the task: its model files and the names in them.

        Raises
        ------
        InputError
            For a directory without the models (built before ``hds-pbd task build``
            wrote them): build it again.
        """
        if not self.models:
            raise InputError(
                "holds no plant models (built by an older hds-pbd): build it again",
                source=str(self.directory / BUILD_FILE),
                field="models",
            )
        return task_plant_model(load_task_model(self.model), self.directory / MODELS_DIR)


def read_task_directory(directory: str | Path) -> TaskDirectory:
    """Find what a built task directory holds, and check its model against the hash.

    Raises
    ------
    InputError
        When ``build.json`` is missing or malformed, a file it names is missing, or the
        model copy's SHA-256 is not the one recorded: naming the file, the key and the
        value.
    """
    directory = Path(directory)
    meta_path = directory / BUILD_FILE
    source = str(meta_path)
    if not directory.is_dir():
        raise InputError("not a directory (a built task: hds-pbd task build)", value=str(directory))
    meta = load_yaml(read_text(source, "task build file"), source)  # JSON is YAML

    def fail(message: str, key: str, value: Any = None) -> InputError:
        return InputError(message, source=source, field=key, value=value)

    if not isinstance(meta, dict):
        raise InputError("must be a JSON object", source=source)
    if meta.get("format") != BUILD_FORMAT:
        raise fail(f"unsupported format (this reads {BUILD_FORMAT})", "format", meta.get("format"))
    names = meta.get("files")
    if not isinstance(names, dict) or set(names) != set(FILES):
        raise fail(f"must map {', '.join(FILES)} to file names", "files", names)
    files: dict[str, Path] = {}
    for role, name in names.items():
        if not isinstance(name, str) or Path(name).name != name:
            raise fail("must be a file name in the directory", f"files.{role}", name)
        files[role] = directory / name
        if not files[role].is_file():
            raise fail(f"missing from {directory}", f"files.{role}", name)
    digest = _sha256(read_bounded(files["model"], "task model"))
    if digest != meta.get("model_sha256"):
        raise fail(
            f"{files['model']} has SHA-256 {digest}: it changed since the build; build again",
            "model_sha256",
            meta.get("model_sha256"),
        )
    for key in ("seed", "seeds_per_primitive"):
        if isinstance(meta.get(key), bool) or not isinstance(meta.get(key), int):
            raise fail("must be a whole number", key, meta.get(key))
    models: list[Path] = []
    for k, name in enumerate(meta.get("models", [])):
        rel = Path(name) if isinstance(name, str) else None
        if rel is None or rel.parent != Path(MODELS_DIR) or rel.name in ("", "..", "."):
            raise fail(f"must be a file name under {MODELS_DIR}/", f"models[{k}]", name)
        if not (directory / rel).is_file():
            raise fail(f"missing from {directory}", f"models[{k}]", name)
        models.append(directory / rel)
    return TaskDirectory(
        directory=directory,
        model=files["model"],
        source=str(meta.get("model", "")),
        seed=meta["seed"],
        seeds_per_primitive=meta["seeds_per_primitive"],
        files=files,
        models=tuple(models),
    )
