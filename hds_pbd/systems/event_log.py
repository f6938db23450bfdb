"""The contact-state event log: one row per change of contact formation.

:class:`ContactEventLogger` watches the recognised formation (for instance the Process
Monitor's output) together with the sensed pose and forces, and appends a row to its abstract
state at every change; :func:`event_log_frame` and :func:`write_event_log` turn the rows into a
pandas DataFrame and a CSV file.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, EventStatus, LeafSystem, State

from hds_pbd.recording import FORCE_COLUMNS, POSE_COLUMNS, SPINDLE_LOAD_CELLS, force_columns
from hds_pbd.systems.periods import HDS_PERIOD_S

EVENT_LOG_COLUMNS = (
    "time",
    "from",
    "to",
    "label",
    *POSE_COLUMNS,
    *FORCE_COLUMNS,
)
"""Columns of the event log CSV and DataFrame (time s, pose m/rad, forces N) of the spindle
(its ``left`` and ``right`` load cells)."""


def event_log_columns(load_cells: Sequence[str] | None = None) -> tuple[str, ...]:
    """The event log's columns for these load cells: :data:`EVENT_LOG_COLUMNS` for the
    spindle's (``None`` or ``("left", "right")``), else the forces as a recording of the
    task names them (``f_<cell>_x, f_<cell>_y`` per load cell,
    :func:`~hds_pbd.recording.force_columns`)."""
    return ("time", "from", "to", "label", *POSE_COLUMNS, *force_columns(load_cells))


_TEXT_COLUMNS = ("from", "to", "label")


@functools.cache
def spindle_labels() -> dict[str, str]:
    """Formation id -> human-readable label (its contact primitives) of the spindle task."""
    from hds_pbd.contact.formations import load_spindle_catalogue

    return {f.id: f.label for f in load_spindle_catalogue().formations}


class EventRow(NamedTuple):
    """One event of the log: the formation changed from ``source`` to ``target``.

    Attributes
    ----------
    time
        Time of the update that saw the change, s.
    source, target
        Formation ids before and after (the ``from`` and ``to`` columns).
    label
        Human-readable label of ``target``.
    x, y, theta, delta
        Sensed spindle pose at the event: m, m, rad, m.
    fl_x, fl_y, fr_x, fr_y
        Sensed support forces at the event (left x, y; right x, y), N.
    """

    time: float
    source: str
    target: str
    label: str
    x: float
    y: float
    theta: float
    delta: float
    fl_x: float
    fl_y: float
    fr_x: float
    fr_y: float


class TaskEventRow(NamedTuple):
    """One event of the log of a task whose load cells are not the spindle's.

    Attributes
    ----------
    time, source, target, label
        As :class:`EventRow`'s.
    x, y, theta, delta
        Sensed part pose at the event (task frame): m, m, rad, m.
    forces
        Sensed force on each load cell at the event, (x, y) per cell in the order of
        ``load_cells``, N; shape (2 * len(load_cells),).
    load_cells
        The load cells, in the order of ``forces``.
    """

    time: float
    source: str
    target: str
    label: str
    x: float
    y: float
    theta: float
    delta: float
    forces: tuple[float, ...]
    load_cells: tuple[str, ...]


def _flat(row: EventRow | TaskEventRow | Sequence[object]) -> tuple[object, ...]:
    if isinstance(row, TaskEventRow):
        return (*row[:8], *row.forces)
    return tuple(row)


@dataclass(frozen=True)
class EventLogState:
    """The abstract state of :class:`ContactEventLogger`.

    Attributes
    ----------
    current
        The formation seen at the latest update.
    rows
        Every event so far, in time order.
    """

    current: str = ""
    rows: tuple[EventRow | TaskEventRow, ...] = ()

    def __copy__(self) -> EventLogState:
        return self

    def __deepcopy__(self, memo: dict) -> EventLogState:
        # Immutable: Drake copies abstract state at every update; sharing is safe.
        return self


class ContactEventLogger(LeafSystem):
    """Logs every change of contact formation with the pose and forces at that moment.

    .. pydrake_system::

        name: ContactEventLogger
        input_ports:
        - formation
        - spindle_pose
        - left_force
        - right_force
        output_ports:
        - events

    (The force inputs are one ``<cell>_force`` per load cell: ``left_force`` and
    ``right_force`` for the spindle's, the default.)

    At initialization the formation on the input is taken as the current one (no row); at
    each periodic update (and at each forced unrestricted update) a formation different
    from the current one appends an :class:`EventRow` and becomes current.

    Ports
    -----
    formation (input, abstract ``str``)
        The recognised contact formation (a state id), e.g. the Process Monitor's
        ``formation``.
    spindle_pose (input, vector, shape (4,))
        Sensed spindle pose: x m, y m, theta rad, delta m.
    <cell>_force (input, vector, shape (2,) each)
        Sensed world (x, y) force on each load cell's fixture, N (``left_force``,
        ``right_force`` for the spindle).
    events (output, abstract ``tuple[EventRow, ...]``)
        Every event logged so far: :class:`EventRow` values for the spindle's load cells,
        :class:`TaskEventRow` values for others.

    State
    -----
    One abstract state, an :class:`EventLogState` (the current formation and the rows).

    Parameters
    ----------
    period_s
        Update period, s; > 0. Default :data:`~hds_pbd.systems.periods.HDS_PERIOD_S`, the
        Process Monitor's.
    labels
        Formation id -> human-readable label, for the ``label`` column; an id without an
        entry is its own label. Default: the spindle task's labels
        (:func:`spindle_labels`); ``{}`` for bare ids.
    load_cells
        The fixtures on load cells, one force input each, in order (default the
        spindle's ``("left", "right")``); unique names, at least one.
    """

    def __init__(
        self,
        period_s: float = HDS_PERIOD_S,
        labels: Mapping[str, str] | None = None,
        load_cells: Sequence[str] = SPINDLE_LOAD_CELLS,
    ) -> None:
        super().__init__()
        if not (isinstance(period_s, int | float) and np.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s must be finite and > 0, got {period_s!r}")
        cells = tuple(str(c) for c in load_cells)
        if not cells or len(set(cells)) != len(cells):
            raise ValueError(f"load_cells must be unique names, at least one; got {cells!r}")
        self._cells = cells
        self._spindle = cells == tuple(SPINDLE_LOAD_CELLS)
        self._labels = dict(spindle_labels() if labels is None else labels)
        self._formation = self.DeclareAbstractInputPort("formation", AbstractValue.Make(""))
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        self._forces = [self.DeclareVectorInputPort(f"{c}_force", 2) for c in cells]
        self._log_index = self.DeclareAbstractState(AbstractValue.Make(EventLogState()))
        self.DeclareAbstractOutputPort(
            "events",
            lambda: AbstractValue.Make(tuple()),
            self._calc_events,
            prerequisites_of_calc={self.abstract_state_ticket(self._log_index)},
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)

    @property
    def load_cells(self) -> tuple[str, ...]:
        """The load cells, in the order of the force inputs and of the rows' forces."""
        return self._cells

    def label(self, formation: str) -> str:
        """The human-readable label of ``formation`` (the id itself without an entry)."""
        return self._labels.get(formation, formation)

    def _held(self, context: Context) -> EventLogState:
        return context.get_abstract_state(self._log_index).get_value()

    def _initialize(self, context: Context, state: State) -> EventStatus:
        held = EventLogState(current=str(self._formation.Eval(context)), rows=())
        state.get_mutable_abstract_state(self._log_index).set_value(held)
        return EventStatus.Succeeded()

    def _update(self, context: Context, state: State) -> EventStatus:
        formation = str(self._formation.Eval(context))
        held = self._held(context)
        if formation == held.current:
            return EventStatus.DidNothing()
        pose = [float(v) for v in self._pose.Eval(context)]
        forces = [float(v) for port in self._forces for v in port.Eval(context)]
        head = (float(context.get_time()), held.current, formation, self.label(formation))
        row: EventRow | TaskEventRow
        if self._spindle:
            row = EventRow(*head, *pose, *forces)
        else:
            row = TaskEventRow(*head, *pose, tuple(forces), self._cells)
        state.get_mutable_abstract_state(self._log_index).set_value(
            EventLogState(current=formation, rows=(*held.rows, row))
        )
        return EventStatus.Succeeded()

    def _calc_events(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).rows)


def event_log_frame(
    rows: Sequence[EventRow | TaskEventRow | Sequence[object]],
    load_cells: Sequence[str] | None = None,
) -> pd.DataFrame:
    """The event log as a DataFrame.

    Parameters
    ----------
    rows
        :class:`EventRow` values (or 12-tuples in the same order), or
        :class:`TaskEventRow` values.
    load_cells
        The load cells of the rows' forces (default: the first :class:`TaskEventRow`'s,
        else the spindle's).

    Returns
    -------
    pandas.DataFrame
        Columns :func:`event_log_columns` (:data:`EVENT_LOG_COLUMNS` for the spindle);
        ``from``, ``to``, ``label`` as text, the others float64; shape
        (len(rows), 8 + 2 per load cell).

    Raises
    ------
    ValueError
        On a row whose field count is not the columns'.
    """
    if load_cells is None:
        task_rows = [r for r in rows if isinstance(r, TaskEventRow)]
        load_cells = task_rows[0].load_cells if task_rows else None
    columns = event_log_columns(load_cells)
    rows = [_flat(r) for r in rows]
    for k, row in enumerate(rows):
        if len(row) != len(columns):
            raise ValueError(f"row {k} has {len(row)} fields, need {len(columns)}")
    data = {
        name: (
            pd.Series([str(r[i]) for r in rows], dtype=object)
            if name in _TEXT_COLUMNS
            else pd.Series([float(r[i]) for r in rows], dtype=np.float64)
        )
        for i, name in enumerate(columns)
    }
    return pd.DataFrame(data, columns=list(columns))


def write_event_log(
    rows: Sequence[EventRow | TaskEventRow | Sequence[object]],
    path: str | Path,
    load_cells: Sequence[str] | None = None,
) -> None:
    """Write the event log as CSV (header :func:`event_log_columns`, one line per event;
    ``load_cells`` as :func:`event_log_frame`'s).

    Read it back with :func:`read_event_log`, or ``pandas.read_csv`` (which parses numeric
    formation ids as numbers unless told ``dtype=str`` for ``from``, ``to``, ``label``).
    """
    from hds_pbd.safeio import atomic_write

    with atomic_write(path, newline="") as f:
        event_log_frame(rows, load_cells).to_csv(f, index=False)


def read_event_log(path: str | Path) -> pd.DataFrame:
    """Read an event log CSV written by :func:`write_event_log`, ids kept as text."""
    return pd.read_csv(
        path,
        dtype={name: object for name in _TEXT_COLUMNS},
        keep_default_na=False,
    )
