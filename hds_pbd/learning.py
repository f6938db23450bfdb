"""What the closed loop learns from demonstration recordings: the state paths the Process
Monitor reads in them, the per-event commands, the contact gaps, and the planner of a
disposition (or of one path to copy).
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hds_pbd.errors import InputError
from hds_pbd.planner import Planner


def _merged(seq: Sequence[str]) -> list[str]:
    out: list[str] = []
    for s in seq:
        if not out or out[-1] != s:
            out.append(s)
    return out


@dc.dataclass
class Learned:
    """What the demonstrations teach the robot: state paths and per-event commands.

    Attributes
    ----------
    recordings : list of Recording
        The demonstrations' signals.
    labels : list of list of str
        The recognised formation at every sample of each recording, as the on-line
        monitor reads it (each change at the sample that confirmed it,
        :func:`~hds_pbd.contact.monitor_api.run_monitor` with ``onset=False``): the
        commands are cut where the loop's monitor will see the events. The state paths in
        ``demonstrations`` stamp each change at its onset instead.
    demonstrations : Demonstrations
        The state paths (time entered, C-space length), as ``hds-pbd learn`` writes them.
    commands : dict
        Per-event commands synthesised from the recordings under ``labels``.
    task : TaskModel
        The task model.
    gaps : dict
        The gap of each formation's loaded contacts in the demonstrations, m, by
        (formation id, primitive label) (:func:`~hds_pbd.contact.localisation.demonstrated_gaps`):
        what the support localiser expects of a contact.
    """

    recordings: list
    labels: list
    demonstrations: Any
    commands: dict
    task: Any
    gaps: dict = dc.field(default_factory=dict)


def learn_from_recordings(
    recordings: Sequence[str | Path] | None = None,
    *,
    task: str | Path | None = None,
    monitor: str | None = None,
    speed_scale: float = 0.5,
) -> Learned:
    """Interpret recordings into state paths and per-event commands.

    Parameters
    ----------
    recordings
        Recording files (default the bundled six of the spindle).
    task
        The planner's task YAML (default the spindle's), or a built task's directory
        (``hds-pbd task build``): the recordings are then of that task (they must be
        given), read by its monitor, and the commands come from its geometry and
        catalogue.
    monitor
        The monitor that reads the recordings (``None``: the task's default,
        :func:`~hds_pbd.contact.task_contact.monitor_kind`).
    speed_scale
        Multiplies the demonstrated speeds.

    Raises
    ------
    InputError
        On a task directory without recordings, or as
        :func:`~hds_pbd.contact.task_contact.load_task_contact` and
        :func:`~hds_pbd.recording.load_recording`.
    """
    from hds_pbd.contact.formations import load_spindle_catalogue, spindle_task_path
    from hds_pbd.contact.localisation import demonstrated_gaps
    from hds_pbd.contact.monitor_api import read_both
    from hds_pbd.contact.task_build import read_task_directory
    from hds_pbd.contact.task_contact import (
        check_recording_task,
        load_task_contact,
        make_task_monitor,
        monitor_kind,
    )
    from hds_pbd.control.synthesis import synthesise_commands
    from hds_pbd.demonstrator import load_default_demonstrations
    from hds_pbd.interpreter import demonstrations_from_visits, interpret
    from hds_pbd.plant.dimensions import DIMENSIONS
    from hds_pbd.recording import load_recording
    from hds_pbd.task import load_task

    contact = None
    if task is not None and Path(task).is_dir():
        contact = load_task_contact(task)
        if recordings is None:
            raise InputError(
                "a task directory's demonstrations must be given (the bundled ones are "
                "the spindle's)",
                field="recordings",
                value=str(task),
            )
        task = read_task_directory(task).files["task"]
    if recordings is None:
        recs = load_default_demonstrations()
        names = [Path(r.source).stem if r.source else f"demo{i + 1}" for i, r in enumerate(recs)]
    else:
        recs = [load_recording(p) for p in recordings]
        names = [Path(p).stem for p in recordings]
    task_model = load_task(str(task or spindle_task_path()))
    kind = monitor_kind(monitor, contact)
    half_length = (
        DIMENSIONS.spindle.half_length if contact is None else contact.geometry.half_length
    )
    monitors: dict[str, Any] = {}
    labels, paths = [], []
    for name, rec in zip(names, recs):
        check_recording_task(rec, contact)
        noise = rec.header.get("noise")
        key = repr(noise)
        if key not in monitors:
            monitors[key] = make_task_monitor(kind, noise, contact)
        # The commands are cut where the loop's monitor, which runs on line, will see
        # each event; the state paths' times are the events' onsets.
        online, stamped = read_both(monitors[key], rec.times, rec.poses, rec.forces)
        labels.append(online)
        paths.append((name, interpret(rec, monitors[key], half_length=half_length, labels=stamped)))
    demos = demonstrations_from_visits(paths, task_model)
    if contact is None:
        catalogue = load_spindle_catalogue()
        commands = synthesise_commands(recs, catalogue, labels=labels, speed_scale=speed_scale)
        gaps = demonstrated_gaps(recs, labels, catalogue)
    else:
        commands = synthesise_commands(
            recs,
            contact.catalogue,
            labels=labels,
            geometry=contact.geometry,
            speed_scale=speed_scale,
        )
        gaps = demonstrated_gaps(recs, labels, contact.catalogue, contact.geometry)
    return Learned(recs, labels, demos, commands, task_model, gaps)


def make_planner(
    learned: Learned,
    disposition: str = "even",
    *,
    exploration: bool = False,
    cost_model: str = "path-length",
    path: str | Sequence[str] | None = None,
) -> Planner:
    """The planner of a named disposition, or one that can only follow ``path``.

    With ``path`` (e.g. ``"2-62-20-1"``, copying a demonstration verbatim) the planner's
    graph has only that path's events: any event off it leaves the robot without a plan.
    """
    from hds_pbd.costs import (
        EXPLORATION_OFF_WU,
        EXPLORATION_ON_WU,
        plan_from_demonstrations,
    )
    from hds_pbd.costs import disposition as weights_of
    from hds_pbd.demos import parse_demonstrations

    task = learned.task
    weights = weights_of(disposition).with_u(
        EXPLORATION_ON_WU if exploration else EXPLORATION_OFF_WU
    )
    demos = learned.demonstrations
    if path is not None:
        states = path.split("-") if isinstance(path, str) else list(path)
        rows = ["demo,step,state,time,length"]
        rows += [f"copy,{k},{s},{k}.0,{'' if k == 0 else 0.01}" for k, s in enumerate(states)]
        demos = parse_demonstrations("\n".join(rows) + "\n", "path", task)
        weights = weights.with_u(EXPLORATION_OFF_WU)
    planner, _ = plan_from_demonstrations(
        task, demos, weights, cost_model, demonstrated_only=path is not None
    )
    return planner


def without_loops(path: Sequence[str]) -> list[str]:
    """The path with every revisit's loop cut out (``2-12-2-12-153`` -> ``2-12-153``)."""
    out: list[str] = []
    for s in path:
        if s in out:
            del out[out.index(s) + 1 :]
        else:
            out.append(s)
    return out


def most_frequent_path(learned: Learned) -> str:
    """The most often demonstrated state path, loops cut out (the first of equals).

    This is what copying a demonstration verbatim executes: its own events in its order,
    without the back-and-forth a person made on the way.
    """
    from collections import Counter

    paths = ["-".join(without_loops(_merged(lab))) for lab in learned.labels]
    return Counter(paths).most_common(1)[0][0]


# What a worker process learned, kept for its later trials (a Monte Carlo worker runs many
# trials of the same few settings). Unbounded on purpose: one entry per distinct set of
# recordings, task, monitor and speed scale, a handful in any experiment.
_LEARNED_CACHE: dict[tuple, Learned] = {}


_DEMOS_CACHE: dict[tuple, Any] = {}


def _cached_demonstrations(path: str, task: Any) -> Any:
    from hds_pbd.demos import load_demonstrations

    key = (path, str(getattr(task, "source", None)))
    if key not in _DEMOS_CACHE:
        _DEMOS_CACHE[key] = load_demonstrations(path, task)
    return _DEMOS_CACHE[key]


def _cached_learned(recordings, task, monitor, speed_scale) -> Learned:
    key = (tuple(recordings) if recordings else None, task, monitor, speed_scale)
    if key not in _LEARNED_CACHE:
        _LEARNED_CACHE[key] = learn_from_recordings(
            recordings, task=task, monitor=monitor, speed_scale=speed_scale
        )
    return _LEARNED_CACHE[key]
