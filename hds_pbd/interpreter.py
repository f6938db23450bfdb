"""The interpreter (seed 000 §3): recordings -> Process Monitor -> state paths -> demonstrations.

Each recording is run through a Process Monitor (sensor signals only); the recognised
formations, with consecutive repeats merged, are the demonstration's state path. For each
state entered it writes the time it was entered and the configuration-space length
travelled since the previous state was entered, in the demonstrations CSV that
``hds-pbd plan`` reads (columns ``demo,step,state,time,length``).

C-space length: ``|Δ(x, y, δ)|`` in metres plus ``|Δθ|`` times the spindle's half-length,
summed along the trajectory after a centred moving average (``smooth_s``, 0.1 s) on samples
``step_s`` (0.05 s) apart, so that sensor noise adds little length of its own.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hds_pbd.contact.monitor_api import (
    ContactMonitor,
    run_monitor,
)
from hds_pbd.demos import Demonstrations, parse_demonstrations
from hds_pbd.errors import InputError
from hds_pbd.metrics import path_agrees
from hds_pbd.plant.dimensions import DIMENSIONS
from hds_pbd.recording import Recording, load_recording
from hds_pbd.safeio import atomic_write, check_output_file
from hds_pbd.task import TaskModel

BRIEF_VISIT_S = 0.025
"""The ground truth's visits shorter than this (s; five samples at the recordings' 200 Hz)
may be in a recognised path or not when it is checked against the truth's
(:func:`hds_pbd.metrics.path_agrees`): no monitor that confirms a change over several
noisy samples can be required to see them, nor blamed for seeing them."""


@dataclass(frozen=True)
class Visit:
    """One recognised state visit: entered at ``time`` (s) after ``length`` (m) of motion."""

    state: str
    time: float
    length: float | None


def smoothed_poses(times: np.ndarray, poses: np.ndarray, smooth_s: float = 0.1) -> np.ndarray:
    """Centred moving average of ``poses`` (n, 4) over about ``smooth_s`` seconds."""
    poses = np.asarray(poses, dtype=float)
    if len(times) < 3 or smooth_s <= 0:
        return poses.copy()
    dt = float(np.median(np.diff(times)))
    half = max(int(round(0.5 * smooth_s / dt)), 0)
    if half == 0:
        return poses.copy()
    padded = np.pad(poses, ((half, half), (0, 0)), mode="edge")
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    return np.stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(4)], 1)


def cspace_increments(
    times: np.ndarray,
    poses: np.ndarray,
    *,
    half_length: float,
    smooth_s: float = 0.1,
    step_s: float = 0.05,
) -> np.ndarray:
    """C-space length travelled up to each sample, m, shape (n,) (0 at the first)."""
    times = np.asarray(times, dtype=float)
    smooth = smoothed_poses(times, poses, smooth_s)
    # Keep samples step_s apart (and always the last), then spread each step's length.
    keep = [0]
    for k in range(1, len(times)):
        if times[k] - times[keep[-1]] >= step_s - 1e-12 or k == len(times) - 1:
            keep.append(k)
    sel = smooth[keep]
    d = np.diff(sel, axis=0)
    seg = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + d[:, 3] ** 2) + np.abs(d[:, 2]) * half_length
    at_keep = np.concatenate([[0.0], np.cumsum(seg)])
    return np.interp(times, times[keep], at_keep)


def interpret(
    recording: Recording,
    monitor: ContactMonitor,
    *,
    half_length: float = DIMENSIONS.spindle.half_length,
    labels: Sequence[str] | None = None,
) -> list[Visit]:
    """The state path a recording shows, with entry times and C-space lengths.

    Parameters
    ----------
    recording
        Sensor signals (its ``truth`` column, if any, is not read).
    monitor
        The Process Monitor algorithm.
    half_length
        Characteristic length that converts yaw to metres, m.
    labels
        ``monitor``'s reading of the recording stamped at the onsets, when already made
        (:func:`~hds_pbd.contact.monitor_api.read_both`); default: read here.
    """
    if labels is None:
        labels = run_monitor(monitor, recording.times, recording.poses, recording.forces)
    travelled = cspace_increments(recording.times, recording.poses, half_length=half_length)
    visits = [Visit(state=labels[0], time=float(recording.times[0]), length=None)]
    last_k = 0
    for k in range(1, len(labels)):
        if labels[k] != labels[k - 1]:
            visits.append(
                Visit(
                    state=labels[k],
                    time=float(recording.times[k]),
                    length=float(travelled[k] - travelled[last_k]),
                )
            )
            last_k = k
    return visits


def truth_path(recording: Recording) -> list[str]:
    """The ground-truth state path of a recording (consecutive repeats merged)."""
    if recording.truth is None:
        raise InputError("no truth column", source=recording.source, field="truth")
    path: list[str] = []
    for label in recording.truth:
        if not path or label != path[-1]:
            path.append(label)
    return path


def demonstrations_csv(paths: Sequence[tuple[str, Sequence[Visit]]]) -> str:
    """``(demo name, visits)`` pairs as the text of a demonstrations CSV (times to 0.1 ms,
    lengths to 1 µm, as every demonstrations file holds them)."""
    text = io.StringIO()
    w = csv.writer(text)
    w.writerow(["demo", "step", "state", "time", "length"])
    for name, visits in paths:
        for step, v in enumerate(visits):
            length = "" if v.length is None or step == 0 else f"{v.length:.6f}"
            w.writerow([name, step, v.state, f"{v.time:.4f}", length])
    return text.getvalue()


def write_demonstrations(paths: Sequence[tuple[str, Sequence[Visit]]], out: str | Path) -> None:
    """Write ``(demo name, visits)`` pairs as a demonstrations CSV, whole or not at all."""
    with atomic_write(out, newline="") as f:
        f.write(demonstrations_csv(paths))


def demonstrations_from_visits(
    paths: Sequence[tuple[str, Sequence[Visit]]],
    task: TaskModel | None = None,
    source: str = "<demonstrations learned from recordings>",
) -> Demonstrations:
    """The :class:`~hds_pbd.demos.Demonstrations` of ``(demo name, visits)`` pairs, with no
    file in between: the numbers as a demonstrations file would hold them, checked as
    :func:`~hds_pbd.demos.load_demonstrations` checks a file (against ``task``)."""
    return parse_demonstrations(demonstrations_csv(paths), source=source, task=task)


def learn(
    recordings: Sequence[str],
    out: str,
    *,
    monitor: str | None = None,
    noise: dict[str, Any] | None = None,
    task: Any = None,
    contact: Any = None,
) -> list[dict[str, Any]]:
    """Interpret recording files and write the demonstrations CSV; returns a summary row each.

    The monitor expects ``noise`` when given, else the noise a recording's header declares
    (``{"pose_std": [...], "force_std": ...}``), else the default sensor noise. With a
    ``task`` (:class:`~hds_pbd.task.TaskModel`), every recognised state must be one of its
    states. ``monitor`` ``None``: :data:`~hds_pbd.contact.monitor_api.DEFAULT_MONITOR`, or
    as :func:`~hds_pbd.contact.task_contact.monitor_kind` picks it with ``contact``. With
    ``contact`` (a built task's :class:`~hds_pbd.contact.task_contact.TaskContact`) the
    recordings are of that task and its monitor reads them (the geometric one, or the
    learned one its directory holds); the C-space
    length converts yaw with its part's half-length. ``out`` is written only when every
    recording was read and checked, and whole (a temporary file renamed into place): a
    failure leaves an earlier ``out`` as it was.

    Raises
    ------
    InputError
        On a bad recording, a recognised state the ``task`` lacks, ``out`` being one of
        the recordings, or ``out`` that cannot be written.
    """
    check_output_file(out, "--out", inputs=recordings)
    from hds_pbd.contact.task_contact import (
        check_recording_task,
        make_task_monitor,
        monitor_kind,
    )

    monitor = monitor_kind(monitor, contact)
    half_length = (
        DIMENSIONS.spindle.half_length if contact is None else contact.geometry.half_length
    )
    monitors: dict[str, Any] = {}
    rows, paths = [], []
    for path in recordings:
        rec = load_recording(path)
        check_recording_task(rec, contact)
        # The noise the monitor expects: as given, else as the recording's header says.
        expected = noise if noise is not None else rec.header.get("noise")
        key = json.dumps(expected, sort_keys=True)
        if key not in monitors:
            monitors[key] = make_task_monitor(monitor, expected, contact)
        visits = interpret(rec, monitors[key], half_length=half_length)
        name = Path(path).stem
        if any(name == n for n, _ in paths):
            name = f"{name}_{len(paths)}"
        paths.append((name, visits))
        summary: dict[str, Any] = {
            "demo": name,
            "recording": str(path),
            "path": [v.state for v in visits],
            "duration_s": float(rec.times[-1] - rec.times[0]),
            "length_m": float(sum(v.length or 0.0 for v in visits)),
        }
        if rec.truth is not None:
            summary["truth_path"] = truth_path(rec)
            summary["path_matches_truth"] = summary["truth_path"] == summary["path"]
            summary["path_agrees_with_truth"] = path_agrees(
                rec.truth, rec.times, summary["path"], brief_s=BRIEF_VISIT_S
            )
        rows.append(summary)
        if task is not None:
            unknown = [s for s in summary["path"] if s not in task.states]
            if unknown:
                raise InputError(
                    f"recognised state not in the task {task.source}",
                    source=str(path),
                    field="state",
                    value=unknown[0],
                )
    write_demonstrations(paths, out)
    return rows


def __getattr__(name: str) -> Any:
    # The ``learn`` command's old name, forwarded to hds_pbd.cli.learn on first use (the
    # command line sits above this module).
    if name == "add_learn_parser":
        from hds_pbd.cli.learn import add_learn_parser

        return add_learn_parser
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
