"""The support localiser as a Drake LeafSystem: the sensed pose, relative to the supports."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    EventStatus,
    LeafSystem,
    State,
)

from hds_pbd.contact.localisation import OffsetEstimate, SupportOffsetEstimator
from hds_pbd.systems.periods import HDS_PERIOD_S
from hds_pbd.systems.timing import timed_update


class SupportLocaliser(LeafSystem):
    """Estimates where the supports are from the recognised contacts, and corrects the pose.

    Every ``period_s`` it takes the Process Monitor's current formation, the sensed pose
    and support forces, and updates a Kalman filter of the supports' offset (Δx, Δy)
    relative to the sensor frame (:class:`~hds_pbd.contact.localisation.SupportOffsetEstimator`).
    Its ``corrected_pose`` output is the sensed pose less that offset: the pose relative
    to the supports as the model and the demonstrations have them, which the Process
    Monitor and the Discrete Event Controller read. Only sensor signals and the monitor's
    output go in. The periodic update is an unrestricted one (it writes only the discrete
    state), so that it reads the sensors in the same pass as the other HDS blocks (see
    :class:`~hds_pbd.systems.HybridForceVelocityController`). A forced unrestricted update
    (``CalcForcedUnrestrictedUpdate``) runs the same update once.

    .. pydrake_system::

        name: SupportLocaliser
        input_ports:
        - spindle_pose
        - left_force
        - right_force
        - formation
        output_ports:
        - corrected_pose
        - offset

    Ports
    -----
    spindle_pose (input, vector (4,))
        Sensed (x m, y m, θ rad, δ m).
    <cell>_force (input, vector (2,) each)
        Sensed world (x, y) force on each load cell's fixture, N, one port per load cell
        of the estimator's geometry (the spindle's ``left_force``, ``right_force``).
    formation (input, abstract ``str``)
        The recognised formation (from the Process Monitor; read only by the update, so a
        monitor fed from ``corrected_pose`` makes no algebraic loop).
    corrected_pose (output, vector (4,))
        ``spindle_pose`` with the estimated offset taken off x and y (direct feedthrough
        of ``spindle_pose``).
    offset (output, vector (3,))
        (Δx m, Δy m, σ m): the estimate and the larger standard deviation of its two
        components.

    Discrete state
    --------------
    (Δx, Δy, Pxx, Pxy, Pyy, samples used), see
    :meth:`~hds_pbd.contact.localisation.OffsetEstimate.to_vector`.

    Parameters
    ----------
    estimator
        The filter (default :class:`SupportOffsetEstimator` () with the default noise).
    period_s
        Sensor rate, s (default :data:`~hds_pbd.systems.periods.HDS_PERIOD_S`).
    """

    def __init__(
        self, estimator: SupportOffsetEstimator | None = None, period_s: float = HDS_PERIOD_S
    ) -> None:
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"SupportLocaliser period_s must be > 0, got {period_s!r}")
        self._estimator = estimator or SupportOffsetEstimator()
        self._period = float(period_s)
        self.compute_time_s = 0.0  # wall time in updates, s (diagnostics, not state)
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        cells = tuple(self._estimator.geometry.load_cells)
        self._forces = [self.DeclareVectorInputPort(f"{c}_force", 2) for c in cells]
        self._formation = self.DeclareAbstractInputPort("formation", AbstractValue.Make(""))
        self._state = self.DeclareDiscreteState(self._estimator.initial().to_vector())
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._periodic)
        self.DeclareForcedUnrestrictedUpdateEvent(self._periodic)
        state_ticket = self.discrete_state_ticket(self._state)
        self.DeclareVectorOutputPort(
            "corrected_pose",
            4,
            self._calc_pose,
            prerequisites_of_calc={state_ticket, self._pose.ticket()},
        )
        self.DeclareVectorOutputPort(
            "offset", 3, self._calc_offset, prerequisites_of_calc={state_ticket}
        )

    @property
    def estimator(self) -> SupportOffsetEstimator:
        """The filter (immutable during a simulation)."""
        return self._estimator

    def estimate(self, context: Context) -> OffsetEstimate:
        """The current estimate held in ``context``."""
        return OffsetEstimate.from_vector(context.get_discrete_state(self._state).get_value())

    def _periodic(self, context: Context, state: State) -> EventStatus:
        return self._update(context, state.get_mutable_discrete_state())

    @timed_update
    def _update(self, context: Context, discrete_state: DiscreteValues) -> EventStatus:
        held = context.get_discrete_state(self._state).get_value()
        forces = np.concatenate([port.Eval(context) for port in self._forces])
        new = self._estimator.update_vector(
            held, self._pose.Eval(context), self._formation.Eval(context), forces, self._period
        )
        discrete_state.get_mutable_vector(self._state).SetFromVector(new)
        return EventStatus.Succeeded()

    def _calc_pose(self, context: Context, output: BasicVector) -> None:
        # SupportOffsetEstimator.corrected, on the state vector (no OffsetEstimate).
        q = np.array(self._pose.Eval(context), float)
        q[:2] -= context.get_discrete_state(self._state).get_value()[:2]
        output.SetFromVector(q)

    def _calc_offset(self, context: Context, output: BasicVector) -> None:
        e = self.estimate(context)
        output.SetFromVector([e.offset[0], e.offset[1], float(e.std.max())])
