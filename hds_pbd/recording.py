"""Recorded time series of a task: what the Process Monitor reads offline.

A recording is a CSV file with one row per sensor sample and the columns

========  ====  =============================================================
column    unit  meaning
========  ====  =============================================================
t         s     sample time, strictly increasing
x, y      m     spindle position in the task plane
theta     rad   spindle yaw
delta     m     spindle axial compression
fl_x      N     left support force, x
fl_y      N     left support force, y
fr_x      N     right support force, x
fr_y      N     right support force, y
truth     --    optional: the contact formation in force (a state id), text
========  ====  =============================================================

in any order; any other column is kept, as text. A task whose load cells are not the
spindle's ``left`` and ``right`` names them in the header, ``"load_cells": ["block"]``
(in the task model's order; ``"task"`` names the task), and has two force columns per load
cell instead of the four above, ``f_<cell>_x`` and ``f_<cell>_y`` (N, in the task frame's
axes): :attr:`Recording.forces` then has shape (n, 2 n_cells). An optional first line
``# {...}`` holds a JSON object, the header (for instance ``{"units": {"t": "s", "x":
"m"}, "task": "spindle", "seed": 3}``); a ``units`` entry that disagrees with the table
above is refused, so that a file in millimetres is never read as metres.

Where pyarrow is installed, a recording can also be a Parquet file (a path ending in
``.parquet``): the same columns (the required ones float64, the others text) and the
header as JSON in the file's schema metadata under ``hds_pbd.header``. It is checked as the
CSV is, its errors naming the 1-based data row.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hds_pbd.errors import InputError, parse_number
from hds_pbd.limits import COLUMN_QUANTITIES, RANGES, check_noise, check_range
from hds_pbd.safeio import csv_rows, read_text
from hds_pbd.task import state_id

POSE_COLUMNS = ("x", "y", "theta", "delta")
"""Columns of the sensed spindle pose, in the order of :attr:`Recording.poses`."""

FORCE_COLUMNS = ("fl_x", "fl_y", "fr_x", "fr_y")
"""Columns of the sensed support forces of the spindle's load cells, in the order of
:attr:`Recording.forces` (another task's: :func:`force_columns`)."""

SPINDLE_LOAD_CELLS = ("left", "right")
"""The load cells whose forces are :data:`FORCE_COLUMNS` (a header without ``load_cells``)."""

LOAD_CELLS_KEY = "load_cells"
"""The header key naming a recording's load cells, in the order of its force columns."""

TIME_COLUMN = "t"
TRUTH_COLUMN = "truth"
NUMERIC_COLUMNS = (TIME_COLUMN, *POSE_COLUMNS, *FORCE_COLUMNS)
"""The required columns, all numbers."""

UNITS: Mapping[str, str] = {
    "t": "s",
    "x": "m",
    "y": "m",
    "theta": "rad",
    "delta": "m",
    "fl_x": "N",
    "fl_y": "N",
    "fr_x": "N",
    "fr_y": "N",
}
"""The unit of every required column; a header's ``units`` must agree with these."""

HEADER_PREFIX = "# "


def force_columns(load_cells: Sequence[str] | None = None) -> tuple[str, ...]:
    """The force columns of a recording of these load cells, in :attr:`Recording.forces`
    order: :data:`FORCE_COLUMNS` for the spindle's (``None`` or ``("left", "right")``),
    else ``f_<cell>_x, f_<cell>_y`` per load cell (``("block",)``: ``f_block_x, f_block_y``).
    """
    if load_cells is None or tuple(load_cells) == SPINDLE_LOAD_CELLS:
        return FORCE_COLUMNS
    return tuple(f"f_{c}_{axis}" for c in load_cells for axis in ("x", "y"))


def header_load_cells(header: Mapping[str, Any]) -> tuple[str, ...]:
    """A header's load cells (:data:`LOAD_CELLS_KEY`; the spindle's without the key)."""
    cells = header.get(LOAD_CELLS_KEY)
    return SPINDLE_LOAD_CELLS if cells is None else tuple(cells)


def _numeric_columns(header: Mapping[str, Any]) -> tuple[str, ...]:
    return (TIME_COLUMN, *POSE_COLUMNS, *force_columns(header_load_cells(header)))


def _quantity(column: str) -> str:
    # The per-load-cell force columns are forces like the spindle's.
    return COLUMN_QUANTITIES.get(column, "force")


PARQUET_HEADER_KEY = b"hds_pbd.header"
"""The Parquet schema-metadata key that holds a recording's JSON header."""


@dataclass(frozen=True, eq=False)
class Recording:
    """One recorded time series, validated.

    The arrays are read-only. Two recordings are equal (``==``) when their data, truth,
    header and frame are exactly equal; the ``source`` is not compared.

    Attributes
    ----------
    times
        Sample times, s; shape (n,), strictly increasing, n >= 2.
    poses
        Sensed spindle pose (x m, y m, theta rad, delta m); shape (n, 4).
    forces
        Sensed load-cell forces, N; shape (n, 2 n_cells): ``(fx, fy)`` of each of
        :attr:`load_cells` in turn (the spindle's left x, left y, right x, right y).
    truth
        The formation in force at each sample (state ids), length n; ``None`` without a
        ``truth`` column.
    header
        The JSON header (``{}`` without one).
    source
        The file it was loaded from (``None`` when built in memory).
    frame
        Every column as read: the required ones as float64, ``truth`` and any other column
        as text; shape (n, n_columns).
    """

    times: np.ndarray
    poses: np.ndarray
    forces: np.ndarray
    truth: list[str] | None
    header: dict[str, Any] = field(default_factory=dict)
    source: str | None = None
    frame: pd.DataFrame = field(default_factory=pd.DataFrame)

    __hash__ = None  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Recording):
            return NotImplemented
        return (
            np.array_equal(self.times, other.times)
            and np.array_equal(self.poses, other.poses)
            and np.array_equal(self.forces, other.forces)
            and self.truth == other.truth
            and self.header == other.header
            and list(self.frame.columns) == list(other.frame.columns)
            and self.frame.equals(other.frame)
        )

    def __len__(self) -> int:
        return int(self.times.shape[0])

    @property
    def load_cells(self) -> tuple[str, ...]:
        """The load cells of :attr:`forces`, in order (the header's ``load_cells``, else
        the spindle's ``("left", "right")``)."""
        return header_load_cells(self.header)

    @property
    def force_columns(self) -> tuple[str, ...]:
        """The columns of :attr:`forces` (:func:`force_columns` of :attr:`load_cells`)."""
        return force_columns(self.load_cells)

    @property
    def extra_columns(self) -> list[str]:
        """Columns beyond the required ones and ``truth``, in file order."""
        known = {*_numeric_columns(self.header), TRUTH_COLUMN}
        return [c for c in self.frame.columns if c not in known]


def make_recording(
    times: Sequence[float] | np.ndarray,
    poses: Sequence[Sequence[float]] | np.ndarray,
    forces: Sequence[Sequence[float]] | np.ndarray,
    truth: Sequence[Any] | None = None,
    header: Mapping[str, Any] | None = None,
    extras: Mapping[str, Sequence[Any]] | None = None,
    source: str | None = None,
) -> Recording:
    """Build a :class:`Recording` from arrays (for instance from a simulation).

    Parameters
    ----------
    times
        Sample times, s; shape (n,), finite, strictly increasing, n >= 2.
    poses
        Shape (n, 4): x m, y m, theta rad, delta m; finite.
    forces
        Shape (n, 2 n_cells): ``(fx, fy)`` of each load cell, N, finite (the spindle's
        left x, left y, right x, right y).
    truth
        Optional formation at each sample, length n (normalised with ``state_id``).
    header
        Optional JSON-serialisable header; its ``units``, if any, must agree with
        :data:`UNITS`; its ``load_cells``, if any, name the load cells (default the
        spindle's two).
    extras
        Optional further columns, each of length n; kept as text.
    source
        Where it came from, for messages.

    Raises
    ------
    ValueError
        On a wrong shape, a non-finite value, time not strictly increasing, fewer than 2
        samples, a truth or extra column of the wrong length, or a bad header.
    """
    t = np.array(times, dtype=float).reshape(-1)
    n = t.shape[0]
    p = np.array(poses, dtype=float)
    f = np.array(forces, dtype=float)
    if n < 2:
        raise ValueError(f"a recording needs at least 2 samples, got {n}")
    head = dict(header or {})
    try:
        _check_header(head, source=source)
        json.dumps(head)
    except InputError as e:
        raise ValueError(str(e)) from None
    except (TypeError, ValueError) as e:
        raise ValueError(f"header must be JSON-serialisable: {e}") from None
    fcols = force_columns(header_load_cells(head))
    for name, arr, width in (("poses", p, 4), ("forces", f, len(fcols))):
        if arr.shape != (n, width):
            raise ValueError(f"{name} must have shape ({n}, {width}), got {arr.shape}")
    for name, arr in (("times", t), ("poses", p), ("forces", f)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ValueError(
            f"times must be strictly increasing: times[{k}] = {float(t[k])!r} "
            f"<= {float(t[k - 1])!r}"
        )
    data: dict[str, Any] = {TIME_COLUMN: t}
    data.update({c: p[:, i] for i, c in enumerate(POSE_COLUMNS)})
    data.update({c: f[:, i] for i, c in enumerate(fcols)})
    labels = None
    if truth is not None:
        labels = [state_id(v) for v in truth]
        if len(labels) != n:
            raise ValueError(f"truth must have {n} labels, got {len(labels)}")
        data[TRUTH_COLUMN] = pd.Series(labels, dtype=object)
    for name, values in (extras or {}).items():
        if name in data or name == TRUTH_COLUMN:
            raise ValueError(f"extra column {name!r} clashes with a recording column")
        column = [str(v) for v in values]
        if len(column) != n:
            raise ValueError(f"extra column {name!r} must have {n} values, got {len(column)}")
        data[name] = pd.Series(column, dtype=object)
    return _build(pd.DataFrame(data), labels, head, source)


def _build(
    frame: pd.DataFrame, truth: list[str] | None, header: dict[str, Any], source: str | None
) -> Recording:
    def frozen(a: np.ndarray) -> np.ndarray:
        a = np.array(a, dtype=float)
        a.setflags(write=False)
        return a

    return Recording(
        times=frozen(frame[TIME_COLUMN].to_numpy()),
        poses=frozen(frame[list(POSE_COLUMNS)].to_numpy()),
        forces=frozen(frame[list(force_columns(header_load_cells(header)))].to_numpy()),
        truth=truth,
        header=header,
        source=source,
        frame=frame,
    )


def _check_header(header: Any, *, source: str | None, line: int | None = None) -> None:
    if not isinstance(header, dict):
        raise InputError(
            f"must be a JSON object after {HEADER_PREFIX!r}, got a {type(header).__name__}",
            source=source,
            line=line,
            field="header",
        )
    if "noise" in header:
        check_noise(header["noise"], source=source, line=line, field="header.noise")
    _check_load_cells(header.get(LOAD_CELLS_KEY, SPINDLE_LOAD_CELLS), source=source, line=line)
    fcols = set(force_columns(header_load_cells(header)))
    units = header.get("units")
    if units is None:
        return
    if not isinstance(units, dict):
        raise InputError(
            "must be an object {column: unit}", source=source, line=line, field="units"
        )
    for column, unit in units.items():
        expected = UNITS.get(column) if column not in fcols else "N"
        if expected is not None and unit != expected:
            raise InputError(
                f"unit disagrees with the recording format ({column} is in {expected})",
                source=source,
                line=line,
                field=f"units.{column}",
                value=unit,
            )


def _check_load_cells(cells: Any, *, source: str | None, line: int | None) -> None:
    ok = (
        isinstance(cells, list | tuple)
        and len(cells) > 0
        and all(isinstance(c, str) and c.isidentifier() and c.isascii() for c in cells)
        and len(set(cells)) == len(cells)
    )
    if not ok:
        raise InputError(
            "must be a non-empty list of distinct load-cell names (letters, digits, _)",
            source=source,
            line=line,
            field=f"header.{LOAD_CELLS_KEY}",
            value=cells,
        )


def load_recording(path: str | Path) -> Recording:
    """Load a recording from a CSV (or Parquet) file; the module docstring gives its columns.

    Parameters
    ----------
    path
        The CSV file, or a ``.parquet`` file (needs pyarrow).

    Returns
    -------
    Recording
        With ``source`` the path as given.

    Raises
    ------
    InputError
        On a missing, empty or binary file, a bad header, a missing or repeated column, a
        row with too many fields, an empty, non-numeric or non-finite value, time not
        strictly increasing, or fewer than 2 samples, naming the file, the 1-based line of
        the file, the column and the value (in a Parquet file, the 1-based data row); on
        a ``.parquet`` file without pyarrow.
    """
    source = str(path)
    if _is_parquet(source):
        return _load_parquet(source)
    text = read_text(source, "recording")
    return parse_recording(text, source=source)


def parse_recording(text: str, source: str = "<recording>") -> Recording:
    """Parse recording CSV text; see :func:`load_recording`."""
    header: dict[str, Any] = {}
    offset = 0
    body = text
    if text.startswith("#"):
        end = text.find("\n")
        first = text if end < 0 else text[: end + 1]
        header = _parse_header(first.rstrip("\r\n"), source)
        body = text[len(first) :]
        offset = 1

    reader = csv.reader(io.StringIO(body))
    columns: list[str] | None = None
    header_line = 0
    for row in csv_rows(reader, source, offset):
        if any(cell.strip() for cell in row):
            columns = [cell.strip() for cell in row]
            header_line = reader.line_num + offset
            break
    if columns is None:
        raise InputError("recording has a header line but no columns", source=source)
    numeric = _numeric_columns(header)
    _check_columns(columns, source, header_line, numeric)

    index = {name: k for k, name in enumerate(columns)}
    values: dict[str, list[Any]] = {name: [] for name in columns}
    previous: float | None = None
    for row in csv_rows(reader, source, offset):
        line = reader.line_num + offset
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(columns):
            raise InputError(
                f"{len(row)} fields, the column header (line {header_line}) has {len(columns)}",
                source=source,
                line=line,
            )
        for name in numeric:
            values[name].append(_number(row[index[name]], source=source, line=line, column=name))
        t = values[TIME_COLUMN][-1]
        if previous is not None and not t > previous:
            raise InputError(
                f"time not strictly increasing (previous sample at {previous!r} s)",
                source=source,
                line=line,
                field=TIME_COLUMN,
                value=row[index[TIME_COLUMN]].strip(),
            )
        previous = t
        if TRUTH_COLUMN in index:
            label = row[index[TRUTH_COLUMN]].strip()
            if not label:
                raise InputError("empty value", source=source, line=line, field=TRUTH_COLUMN)
            values[TRUTH_COLUMN].append(state_id(label))
        for name in columns:
            if name not in numeric and name != TRUTH_COLUMN:
                values[name].append(row[index[name]])

    n = len(values[TIME_COLUMN])
    if n < 2:
        raise InputError(
            f"a recording needs at least 2 samples, found {n}",
            source=source,
            line=header_line,
        )
    frame = pd.DataFrame(
        {
            name: (
                np.array(values[name], dtype=float)
                if name in numeric
                else pd.Series(values[name], dtype=object)
            )
            for name in columns
        }
    )
    truth = list(values[TRUTH_COLUMN]) if TRUTH_COLUMN in index else None
    return _build(frame, truth, header, source)


def _parse_header(line: str, source: str) -> dict[str, Any]:
    if not line.startswith(HEADER_PREFIX):
        raise InputError(
            f"a header line must start with {HEADER_PREFIX!r} followed by a JSON object",
            source=source,
            line=1,
            field="header",
        )
    try:
        header = json.loads(line[len(HEADER_PREFIX) :])
    except json.JSONDecodeError as e:
        raise InputError(
            f"broken JSON: {e.msg} (column {e.colno + len(HEADER_PREFIX)})",
            source=source,
            line=1,
            field="header",
        ) from None
    except RecursionError:
        raise InputError("JSON nested too deeply", source=source, line=1, field="header") from None
    _check_header(header, source=source, line=1)
    return header


def _check_columns(
    columns: list[str], source: str, line: int | None, numeric: Sequence[str] = NUMERIC_COLUMNS
) -> None:
    for name in columns:
        if not name:
            raise InputError("empty column name", source=source, line=line)
        if columns.count(name) > 1:
            raise InputError("column appears twice", source=source, line=line, field=name)
    for name in numeric:
        if name not in columns:
            raise InputError(
                f"missing column (header is {','.join(columns)}; need "
                f"{','.join(numeric)}[,{TRUTH_COLUMN}])",
                source=source,
                line=line,
                field=name,
            )


def _number(text: str, *, source: str, line: int, column: str) -> float:
    value = parse_number(text, source=source, line=line, field=column)
    rng = RANGES[_quantity(column)]
    if not rng.lo <= value <= rng.hi:
        check_range(
            value,
            _quantity(column),
            source=source,
            line=line,
            field=column,
            shown=text.strip(),
        )
    return value


def _is_parquet(path: str | Path) -> bool:
    return str(path).lower().endswith(".parquet")


def _pyarrow(source: str) -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise InputError(
            "a .parquet recording needs the pyarrow package (pip install pyarrow); "
            "use a .csv file otherwise",
            source=source,
        ) from None
    return pyarrow


def _load_parquet(source: str) -> Recording:
    pa = _pyarrow(source)
    try:
        table = pa.parquet.read_table(source)
    except FileNotFoundError:
        raise InputError("no such recording", source=source) from None
    except (OSError, pa.ArrowException) as e:
        raise InputError(f"not a readable Parquet file ({e})", source=source) from None
    meta = table.schema.metadata or {}
    header: dict[str, Any] = {}
    if PARQUET_HEADER_KEY in meta:
        try:
            header = json.loads(meta[PARQUET_HEADER_KEY])
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise InputError(f"broken JSON header: {e}", source=source, field="header") from None
        _check_header(header, source=source)
    columns = list(table.column_names)
    numeric = _numeric_columns(header)
    _check_columns(columns, source, None, numeric)
    frame = table.to_pandas()
    data: dict[str, Any] = {}
    for name in columns:
        if name in numeric:
            try:
                values = frame[name].to_numpy(dtype=float)
            except (TypeError, ValueError):
                raise InputError(
                    f"column type {table.schema.field(name).type} is not numeric",
                    source=source,
                    field=name,
                ) from None
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                row = int(bad[0])
                raise InputError(
                    f"data row {row + 1}: must be finite",
                    source=source,
                    field=name,
                    value=values[row],
                )
            rng = RANGES[_quantity(name)]
            bad = np.flatnonzero((values < rng.lo) | (values > rng.hi))
            if bad.size:
                row = int(bad[0])
                raise InputError(
                    f"data row {row + 1}: must be in {rng.text()} (see docs/limits.md)",
                    source=source,
                    field=name,
                    value=float(values[row]),
                )
            data[name] = values
        else:
            cells = frame[name]
            if cells.isna().any():
                row = int(np.flatnonzero(cells.isna().to_numpy())[0])
                raise InputError(f"data row {row + 1}: empty value", source=source, field=name)
            data[name] = pd.Series([str(c) for c in cells], dtype=object)
    times = data[TIME_COLUMN]
    if len(times) < 2:
        raise InputError(f"a recording needs at least 2 samples, found {len(times)}", source=source)
    back = np.flatnonzero(~(np.diff(times) > 0))
    if back.size:
        row = int(back[0]) + 1
        raise InputError(
            f"data row {row + 1}: time not strictly increasing (previous sample at "
            f"{times[row - 1]!r} s)",
            source=source,
            field=TIME_COLUMN,
            value=times[row],
        )
    truth = None
    if TRUTH_COLUMN in data:
        truth = [state_id(label) for label in data[TRUTH_COLUMN]]
        data[TRUTH_COLUMN] = pd.Series(truth, dtype=object)
    return _build(pd.DataFrame(data), truth, header, source)


def _save_parquet(recording: Recording, path: str | Path) -> None:
    pa = _pyarrow(str(path))
    frame = recording.frame
    numeric = _numeric_columns(recording.header)
    arrays = [
        pa.array(frame[name].to_numpy(dtype=float), type=pa.float64())
        if name in numeric
        else pa.array([str(c) for c in frame[name]], type=pa.string())
        for name in frame.columns
    ]
    table = pa.Table.from_arrays(arrays, names=list(frame.columns))
    if recording.header:
        table = table.replace_schema_metadata(
            {PARQUET_HEADER_KEY: json.dumps(recording.header).encode()}
        )
    from hds_pbd.safeio import atomic_path

    with atomic_path(path) as tmp:
        pa.parquet.write_table(table, str(tmp))


def save_recording(recording: Recording, path: str | Path) -> None:
    """Write a recording so that :func:`load_recording` reads it back equal.

    A path ending in ``.parquet`` is written as Parquet (needs pyarrow; the header in the
    schema metadata); any other as CSV. In the CSV the header, when not empty, goes on the
    first line as ``# {json}``; the columns in the order of ``recording.frame``; numbers
    with ``repr`` (the shortest text that reads back to the same float64), text columns as
    they are.

    Parameters
    ----------
    recording
        What to write.
    path
        The CSV or ``.parquet`` file (replaced whole: written to a temporary file beside it
        and renamed into place, so that a failure leaves an earlier file as it was).
    """
    if _is_parquet(path):
        _save_parquet(recording, path)
        return
    frame = recording.frame
    out = io.StringIO()
    if recording.header:
        out.write(HEADER_PREFIX + json.dumps(recording.header) + "\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(list(frame.columns))
    numeric_names = _numeric_columns(recording.header)
    numeric = [name in numeric_names for name in frame.columns]
    columns = [frame[name].tolist() for name in frame.columns]
    for k in range(len(frame)):
        writer.writerow(
            [repr(float(col[k])) if num else str(col[k]) for col, num in zip(columns, numeric)]
        )
    from hds_pbd.safeio import write_text_atomic

    write_text_atomic(path, out.getvalue())


def dimensions_header() -> dict[str, Any]:
    """The task dimensions a recording's header states (m, N/m; poses x m, y m, θ rad, δ m).

    One definition for every writer of recordings (the simulated demonstrator and the
    teleoperation), so that their headers agree.
    """
    from hds_pbd.plant.dimensions import DIMENSIONS

    sp, su = DIMENSIONS.spindle, DIMENSIONS.supports
    return {
        "spindle_free_length_m": sp.free_length,
        "spindle_radius_m": sp.radius,
        "cap_travel_m": sp.cap_travel,
        "spring_N_per_m": sp.spring_stiffness,
        "support_gap_m": su.gap,
        "rebate_depth_m": su.rebate_depth,
        "rebate_width_m": su.rebate_width,
        "lip_m": su.lip,
        "start_pose": list(DIMENSIONS.start_pose),
        "goal_pose": list(DIMENSIONS.goal_pose),
    }
