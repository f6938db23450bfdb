"""The one recording writer of free-part sessions (simulated demonstrations and
teleoperation): the sensed columns, the labelled truth and the analysis columns.

The columns: t, x, y, theta, delta, the forces (the spindle's fl_x, fl_y, fr_x, fr_y;
another task's ``f_<cell>_x, f_<cell>_y`` per load cell, :func:`hds_pbd.recording
.force_columns`) (sensed), truth, then vx, vy, vtheta, vdelta (true velocities), hand_fx,
hand_fy, hand_tz (the hand's actuation), the caller's own columns, the true pose
(:data:`TRUE_POSE_COLUMNS`) and the loaded load cells (:data:`LOADED_COLUMN`), rounded far
below the sensor noise to keep the files small.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Mapping
from typing import Any

import numpy as np

from hds_pbd.contact.formations import SEATED_ID
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.task_contact import TaskContact
from hds_pbd.errors import InputError
from hds_pbd.recording import (
    LOAD_CELLS_KEY,
    POSE_COLUMNS,
    SPINDLE_LOAD_CELLS,
    UNITS,
    Recording,
    dimensions_header,
    force_columns,
    make_recording,
)

__all__ = [
    "LOADED_COLUMN",
    "LOADED_FORCE",
    "TASK_NAME",
    "TRUE_POSE_COLUMNS",
    "SessionSamples",
    "loaded_text",
    "number_column",
    "relabel",
    "session_recording",
]

LOADED_FORCE = 0.05
"""A support counts as in contact for the ground truth above this true force, N."""

TASK_NAME = "spindle"

TRUE_POSE_COLUMNS = ("truth_x", "truth_y", "truth_theta", "truth_delta")
"""Extra columns of the true (noise-free) pose, m, m, rad, m: for analysis and relabelling
only (a Process Monitor reads the sensed columns)."""

LOADED_COLUMN = "truth_loaded"
"""Extra column naming the load cells whose true force exceeds :data:`LOADED_FORCE`:
``-`` (none), ``L``, ``R`` or ``LR`` for the spindle's supports; another task's load
cells by name joined with ``+`` (``block``, ``left+right``), ``-`` for none."""

# What a recording's numbers are rounded to (decimals): far below the sensor noise.
TIME_DECIMALS = 6  # 1 µs
POSE_DECIMALS = 7  # 0.1 µm, 0.1 µrad
FORCE_DECIMALS = 5  # 10 µN

_ANALYSIS_UNITS = {
    "vx": "m/s",
    "vy": "m/s",
    "vtheta": "rad/s",
    "vdelta": "m/s",
    "hand_fx": "N",
    "hand_fy": "N",
    "hand_tz": "N*m",
}
_TRUTH_UNITS = {"truth_x": "m", "truth_y": "m", "truth_theta": "rad", "truth_delta": "m"}


def loaded_text(left: bool, right: bool) -> str:
    """The :data:`LOADED_COLUMN` text of which supports are loaded."""
    return ("L" if left else "") + ("R" if right else "") or "-"


def _loaded_cells_text(flags: np.ndarray, cells: tuple[str, ...], spindle: bool) -> str:
    if spindle:
        return loaded_text(bool(flags[0]), bool(flags[1]))
    return "+".join(c for c, on in zip(cells, flags) if on) or "-"


def _units(cells: tuple[str, ...], spindle: bool) -> dict[str, str]:
    if spindle:
        return dict(UNITS)
    sensed = {k: v for k, v in UNITS.items() if k in ("t", *POSE_COLUMNS)}
    return {**sensed, **{c: "N" for c in force_columns(cells)}}


def _parse_loaded(text: str, cells: tuple[str, ...], spindle: bool) -> list[bool]:
    if spindle:
        return ["L" in text, "R" in text]
    names = set(text.split("+"))
    return [c in names for c in cells]


@dc.dataclass(frozen=True)
class SessionSamples:
    """The logged signals of a free-spindle session, one row per recorded sample.

    Attributes
    ----------
    times : numpy.ndarray, shape (n,)
        s.
    poses, true_poses : numpy.ndarray, shape (n, 4)
        Sensed and true pose (x m, y m, θ rad, δ m).
    forces, true_forces : numpy.ndarray, shape (n, 2 n_cells)
        Sensed and true load-cell forces, ``(fx, fy)`` of each load cell in the task
        model's order (the spindle's fl_x, fl_y, fr_x, fr_y), N.
    velocities : numpy.ndarray, shape (n, 4)
        True velocities (vx, vy m/s, vθ rad/s, vδ m/s).
    wrench : numpy.ndarray, shape (n, 3)
        The hand's net actuation (fx, fy N, τz N·m).
    """

    times: np.ndarray
    poses: np.ndarray
    forces: np.ndarray
    true_poses: np.ndarray
    true_forces: np.ndarray
    velocities: np.ndarray
    wrench: np.ndarray


def number_column(values: np.ndarray) -> list[str]:
    """An analysis column's text (6 significant digits)."""
    return [f"{v:.6g}" for v in values]


def session_recording(
    samples: SessionSamples,
    *,
    lead: Mapping[str, Any],
    middle: Mapping[str, Any],
    after_truth: Mapping[str, Any],
    wall_s: float,
    columns: Mapping[str, list[str]],
    units: Mapping[str, str],
    tail: Mapping[str, Any] | None = None,
    contact: TaskContact | None = None,
    task_header: Mapping[str, Any] | None = None,
) -> Recording:
    """A session's samples as a recording, its truth labelled from the true pose.

    Parameters
    ----------
    samples
        The session's signals.
    lead
        The header's first fields (task, source, strategy, seed, noise, periods); the
        dimensions follow them.
    middle
        Header fields after the dimensions, before ``truth_formations``.
    after_truth
        Header fields after ``truth_formations``, before ``seated``.
    wall_s
        The session's wall time, s (the header's ``wall_s``, after ``seated``).
    columns
        The caller's own columns, after the hand's actuation.
    units
        Their units, after the analysis columns' in the header's ``units``.
    tail
        Header fields after ``units``.
    contact
        A built task's geometry and catalogue (the truth's labeller and its load cells);
        ``None``: the shipped spindle's. With it the header names the load cells
        (``load_cells``) after ``lead`` and holds ``task_header`` in place of the
        spindle's dimensions.
    task_header
        With ``contact``: the header's ``task_model`` entry (e.g. start and goal poses).

    Returns
    -------
    Recording
    """
    if contact is None:
        labeller = FormationLabeller()
    else:
        labeller = FormationLabeller(contact.catalogue, contact.geometry)
    cells = tuple(labeller.geometry.load_cells)
    spindle = contact is None
    flat = np.asarray(samples.true_forces, dtype=float)
    loaded = np.linalg.norm(flat.reshape(len(flat), len(cells), 2), axis=2) > LOADED_FORCE
    # The truth is labelled from the true pose as written, so that relabelling reproduces
    # it from the file alone.
    true_poses = np.round(samples.true_poses, POSE_DECIMALS)
    truth = labeller.labels(true_poses, loaded)
    described = (
        {"dimensions": dimensions_header()}
        if spindle
        else {LOAD_CELLS_KEY: list(cells), "task_model": dict(task_header or {})}
    )
    header = {
        **lead,
        **described,
        **middle,
        "truth_formations": {
            fid: labeller.catalogue.by_id(fid).label for fid in dict.fromkeys(truth)
        },
        **after_truth,
        "seated": truth[-1] == SEATED_ID,
        "wall_s": round(wall_s, 2),
        "units": {**_units(cells, spindle), **_ANALYSIS_UNITS, **units, **_TRUTH_UNITS},
        **(tail or {}),
    }
    v, w = samples.velocities, samples.wrench
    extras = {
        "vx": number_column(v[:, 0]),
        "vy": number_column(v[:, 1]),
        "vtheta": number_column(v[:, 2]),
        "vdelta": number_column(v[:, 3]),
        "hand_fx": number_column(w[:, 0]),
        "hand_fy": number_column(w[:, 1]),
        "hand_tz": number_column(w[:, 2]),
        **columns,
    }
    for k, name in enumerate(TRUE_POSE_COLUMNS):
        extras[name] = [repr(float(v)) for v in true_poses[:, k]]
    extras[LOADED_COLUMN] = [_loaded_cells_text(row, cells, spindle) for row in loaded]
    times = np.round(samples.times, TIME_DECIMALS)
    poses = np.round(samples.poses, POSE_DECIMALS)
    forces = np.round(samples.forces, FORCE_DECIMALS)
    return make_recording(times, poses, forces, truth=truth, header=header, extras=extras)


def relabel(recording: Recording, labeller: Any = None) -> Recording:
    """The recording with its ``truth`` (and header ``truth_formations``) recomputed from its
    true-pose and loaded-support columns, e.g. after the formation catalogue changed.

    ``labeller`` (default the shipped spindle's) must be of the recording's task: a
    recording of another task needs its own (``FormationLabeller(C, G)``).

    Raises
    ------
    InputError
        When the recording lacks the true-pose or loaded columns.
    """
    frame = recording.frame
    missing = [c for c in (*TRUE_POSE_COLUMNS, LOADED_COLUMN) if c not in frame.columns]
    if missing:
        raise InputError(
            "cannot relabel without the true-pose columns",
            source=recording.source,
            field=missing[0],
        )
    labeller = labeller or FormationLabeller()
    cells = tuple(labeller.geometry.load_cells)
    if cells != recording.load_cells:
        raise InputError(
            f"the recording's load cells are not the labeller's ({', '.join(cells)})",
            source=recording.source,
            field=f"header.{LOAD_CELLS_KEY}",
            value=list(recording.load_cells),
        )
    spindle = LOAD_CELLS_KEY not in recording.header and cells == SPINDLE_LOAD_CELLS
    poses = frame[list(TRUE_POSE_COLUMNS)].astype(float).to_numpy()
    text = frame[LOADED_COLUMN].astype(str).tolist()
    loaded = np.array([_parse_loaded(t, cells, spindle) for t in text])
    truth = labeller.labels(poses, loaded)
    header = dict(recording.header)
    header["truth_formations"] = {
        fid: labeller.catalogue.by_id(fid).label for fid in dict.fromkeys(truth)
    }
    header["seated"] = truth[-1] == SEATED_ID
    known = {"t", "x", "y", "theta", "delta", *recording.force_columns, "truth"}
    extras = {c: frame[c].astype(str).tolist() for c in frame.columns if c not in known}
    return make_recording(
        recording.times,
        recording.poses,
        recording.forces,
        truth=truth,
        header=header,
        extras=extras,
        source=recording.source,
    )
