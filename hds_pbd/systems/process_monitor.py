"""The Process Monitor and the ground-truth labeller as Drake LeafSystems."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, EventStatus, LeafSystem, State

from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, ContactMonitor, MonitorState
from hds_pbd.systems.periods import HDS_PERIOD_S
from hds_pbd.systems.timing import timed_update

if TYPE_CHECKING:
    from pydrake.multibody.plant import ContactResults, MultibodyPlant


@dataclass(frozen=True)
class ProcessMonitorState:
    """Abstract state of :class:`ProcessMonitor`.

    Attributes
    ----------
    monitor
        The algorithm's state (current formation, hysteresis bookkeeping).
    events
        Every event so far, ``(t s, from, to)``, in order.
    """

    monitor: MonitorState
    events: tuple[tuple[float, str, str], ...] = ()

    def __copy__(self) -> ProcessMonitorState:
        return self

    def __deepcopy__(self, memo: dict) -> ProcessMonitorState:
        # Immutable: Drake copies abstract state at every update; sharing is safe.
        return self


class ProcessMonitor(LeafSystem):
    """γ(k) = δ(γ(k-1), ψ(x(t))): the contact formation, from sensor signals only.

    .. pydrake_system::

        name: ProcessMonitor
        input_ports:
        - spindle_pose
        - left_force
        - right_force
        output_ports:
        - formation
        - events

    The state is updated at initialization, every ``period_s``, and on a forced
    unrestricted update (``CalcForcedUnrestrictedUpdate``).

    Ports
    -----
    spindle_pose (input, vector (4,))
        Sensed (x m, y m, θ rad, δ m).
    left_force, right_force (input, vector (2,) each)
        Sensed world (x, y) force on each support, N. For other ``load_cells``: one port
        ``<fixture>_force`` per load cell instead, in the task frame's axes.
    formation (output, abstract ``str``)
        The current formation's id.
    events (output, abstract ``tuple[(t, from, to), ...]``)
        The event stream so far.

    State
    -----
    One abstract state, a :class:`ProcessMonitorState`.

    Parameters
    ----------
    monitor
        The algorithm (default: :data:`~hds_pbd.contact.monitor_api.DEFAULT_MONITOR`, with the
        default noise model); see
        :func:`hds_pbd.contact.monitors.make_monitor`.
    period_s
        Sensor rate, seconds (default :data:`~hds_pbd.systems.periods.HDS_PERIOD_S`).
    load_cells
        The task's load cells, in the order the monitor reads their forces
        (``TaskGeometry.load_cells``; default the spindle's ``("left", "right")``).
    """

    def __init__(
        self,
        monitor: ContactMonitor | None = None,
        period_s: float = HDS_PERIOD_S,
        load_cells: Sequence[str] = ("left", "right"),
    ) -> None:
        super().__init__()
        self.compute_time_s = 0.0  # wall time in updates, s (diagnostics, not state)
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        if monitor is None:
            from hds_pbd.contact.monitors import make_monitor  # the monitors load when needed

            monitor = make_monitor(DEFAULT_MONITOR)
        self._monitor = monitor
        cells = _check_cells(load_cells)
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        self._cells = [self.DeclareVectorInputPort(f"{c}_force", 2) for c in cells]
        initial = ProcessMonitorState(monitor=self._monitor.initial_state())
        self._index = self.DeclareAbstractState(AbstractValue.Make(initial))
        ticket = {self.abstract_state_ticket(self._index)}
        self.DeclareAbstractOutputPort(
            "formation",
            lambda: AbstractValue.Make(""),
            self._calc_formation,
            prerequisites_of_calc=ticket,
        )
        self.DeclareAbstractOutputPort(
            "events",
            lambda: AbstractValue.Make(()),
            self._calc_events,
            prerequisites_of_calc=ticket,
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)

    @property
    def monitor(self) -> ContactMonitor:
        """The algorithm (immutable during a simulation)."""
        return self._monitor

    @timed_update
    def _update(self, context: Context, state: State) -> EventStatus:
        return self._step(context, state)

    def _step(self, context: Context, state: State) -> EventStatus:
        held: ProcessMonitorState = context.get_abstract_state(self._index).get_value()
        forces = np.concatenate([port.Eval(context) for port in self._cells])
        t = context.get_time()
        new = self._monitor.step(held.monitor, t, self._pose.Eval(context), forces)
        if new == held.monitor:
            return EventStatus.DidNothing()
        events = held.events
        if new.current != held.monitor.current:
            events = events + ((t, held.monitor.current, new.current),)
        state.get_mutable_abstract_state(self._index).set_value(
            ProcessMonitorState(monitor=new, events=events)
        )
        return EventStatus.Succeeded()

    def _calc_formation(self, context: Context, output: AbstractValue) -> None:
        output.set_value(context.get_abstract_state(self._index).get_value().monitor.current)

    def _calc_events(self, context: Context, output: AbstractValue) -> None:
        output.set_value(context.get_abstract_state(self._index).get_value().events)


class GroundTruthFormation(LeafSystem):
    """The formation in force, from the simulator's true pose and contact results.

    For training and scoring only (a real robot has no such signal). Stateless: the output
    is a function of the inputs.

    .. pydrake_system::

        name: GroundTruthFormation
        input_ports:
        - true_pose
        - contact_results
        output_ports:
        - formation

    Ports
    -----
    true_pose (input, vector (4,))
        Noise-free (x m, y m, θ rad, δ m).
    contact_results (input, abstract ``ContactResults``)
        The plant's contact results.
    formation (output, abstract ``str``)
        The formation in force (the id, as the Process Monitor's output has it).

    Parameters
    ----------
    plant
        The plant with a body ``<fixture>_support`` per load cell.
    labeller
        Geometry-to-formation labelling (default the spindle's, tolerance 0.5 mm); for
        another task ``FormationLabeller(catalogue, geometry)``.
    min_force
        A support carries contact when its contact forces sum to more than this, N.
    load_cells
        The fixtures on load cells (default the spindle's ``("left", "right")``).
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        labeller: FormationLabeller | None = None,
        min_force: float = 0.05,
        load_cells: Sequence[str] = ("left", "right"),
    ) -> None:
        from pydrake.multibody.plant import ContactResults  # loaded with a plant anyway

        super().__init__()
        self._labeller = labeller or FormationLabeller()
        self._min_force = float(min_force)
        self._cells = _check_cells(load_cells)
        self._side_of_body = {
            int(plant.GetBodyByName(f"{side}_support").index()): side for side in self._cells
        }
        self._side_of_geometry = {}
        for index, side in self._side_of_body.items():
            body = plant.get_body(type(plant.world_body().index())(index))
            for g in plant.GetCollisionGeometriesForBody(body):
                self._side_of_geometry[g] = side
        self._pose = self.DeclareVectorInputPort("true_pose", 4)
        self._contacts = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self.DeclareAbstractOutputPort("formation", lambda: AbstractValue.Make(""), self._calc)

    def loaded_sides(self, results: ContactResults) -> list[str]:
        """The supports whose contact forces sum to more than ``min_force``."""
        total = {side: np.zeros(3) for side in self._cells}
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            for g in (surface.id_M(), surface.id_N()):
                side = self._side_of_geometry.get(g)
                if side is not None:
                    total[side] += info.F_Ac_W().translational()
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            for b in (info.bodyA_index(), info.bodyB_index()):
                side = self._side_of_body.get(int(b))
                if side is not None:
                    total[side] += info.contact_force()
        return [s for s in self._cells if np.linalg.norm(total[s]) > self._min_force]

    def formation(self, true_pose: np.ndarray, results: ContactResults) -> str:
        """The formation in force at ``true_pose`` (4,) with these contact results: what the
        ``formation`` output computes from its inputs, for a caller outside a diagram."""
        return self._labeller.label(true_pose, self.loaded_sides(results))

    def _calc(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self.formation(self._pose.Eval(context), self._contacts.Eval(context)))


def _check_cells(load_cells: Sequence[str]) -> tuple[str, ...]:
    """The load cells as a tuple of distinct, non-empty names (``ValueError`` otherwise)."""
    cells = tuple(str(c) for c in load_cells)
    if not cells or len(set(cells)) != len(cells) or not all(cells):
        raise ValueError(f"load_cells must be distinct non-empty names, got {load_cells!r}")
    return cells
