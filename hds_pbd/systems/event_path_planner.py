"""The Event Path Planner as a Drake LeafSystem.

σ(k) = the least-cost event path from the current contact state γ(k) to the goal. The
decisions (keep, advance, replan, restart) are
:meth:`hds_pbd.planner_policy.PlannerPolicy.step`, a pure step over a frozen
:class:`~hds_pbd.planner_policy.PlannerState`; this system only reads its ports, calls the
step and keeps the state, and the count of replans, in its Context.
"""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem, State

from hds_pbd.costs import CostModel, Weights, plan_from_demonstrations
from hds_pbd.demos import Demonstrations
from hds_pbd.planner import Planner
from hds_pbd.planner_policy import NO_PLAN, PlannerParams, PlannerPolicy, PlannerState
from hds_pbd.systems.periods import HDS_PERIOD_S
from hds_pbd.systems.timing import timed_update
from hds_pbd.task import TaskModel

__all__ = ["NO_PLAN", "EventPathPlanner", "PlannerState"]


class EventPathPlanner(LeafSystem):
    """Plans, and replans on unexpected events, the event path to the goal.

    .. pydrake_system::

        name: EventPathPlanner
        input_ports:
        - formation
        - stalls (optional)
        output_ports:
        - event_path
        - plan
        - next_state
        - replans
        - restarts

    The state is updated at initialization (the first plan), every ``period_s``, and on a
    forced unrestricted update (``CalcForcedUnrestrictedUpdate``).

    Ports
    -----
    formation (input, abstract ``str``)
        The current contact state γ(k), e.g. the Process Monitor's ``formation``.
    stalls (input, vector, shape (1,), optional)
        A running count of stalls from the controller (e.g. the Discrete Event
        Controller's ``stalls``): each increase means the planned next event was commanded
        and did not happen. It counts as a failure of that event and the planner replans
        from the current state. Left unconnected, only unexpected events make replans.
    event_path (output, abstract ``tuple[str, ...]``)
        The planned states from the current one to the goal; ``()`` when no plan exists.
    plan (output, abstract :class:`~hds_pbd.planner.Plan`)
        The same path with its cost and per-event breakdown.
    next_state (output, abstract ``str``)
        The state the next event should reach; ``""`` at the goal or without a plan.
    replans (output, vector, shape (1,))
        Number of replans after the first plan (unexpected events, stalls, and states off
        the graph).
    restarts (output, vector, shape (1,))
        How many times the robot has been sent back to its starting state (see
        ``restart_after_s``).

    State
    -----
    One abstract state, a :class:`PlannerState` (the plan and its bookkeeping), and one
    discrete state of size 1, the ``replans`` count.

    Parameters
    ----------
    planner
        The algorithm (see :class:`~hds_pbd.planner.Planner`), built once for a disposition.
    period_s
        Update period, seconds (default :data:`~hds_pbd.systems.periods.HDS_PERIOD_S`, the
        Process Monitor's rate).
    failure_factor, confirm_s, retreat, restart_after_s, max_restarts
        How failures are counted and penalised (a flicker forgiven), the way out of a dead
        end, and when the robot is sent back home to start again: see
        :class:`~hds_pbd.planner_policy.PlannerParams` (checked once, there).
    """

    def __init__(
        self,
        planner: Planner,
        period_s: float = HDS_PERIOD_S,
        failure_factor: float = 1.0,
        confirm_s: float = 0.0,
        retreat: bool = True,
        restart_after_s: float = math.inf,
        max_restarts: int = 2,
    ) -> None:
        super().__init__()
        self.compute_time_s = 0.0  # wall time in updates, s (diagnostics, not state)
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        params = PlannerParams(
            failure_factor=failure_factor,
            confirm_s=confirm_s,
            retreat=retreat,
            restart_after_s=restart_after_s,
            max_restarts=max_restarts,
        )
        self._policy = PlannerPolicy(planner, params)
        self._formation = self.DeclareAbstractInputPort("formation", AbstractValue.Make(""))
        self._stalls = self.DeclareVectorInputPort("stalls", 1)
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(PlannerState()))
        self._replans_index = self.DeclareDiscreteState(1)
        ticket = {self.abstract_state_ticket(self._plan_index)}
        self.DeclareAbstractOutputPort(
            "event_path",
            lambda: AbstractValue.Make(tuple()),
            self._calc_event_path,
            prerequisites_of_calc=ticket,
        )
        self.DeclareAbstractOutputPort(
            "plan",
            lambda: AbstractValue.Make(NO_PLAN),
            self._calc_plan,
            prerequisites_of_calc=ticket,
        )
        self.DeclareAbstractOutputPort(
            "next_state",
            lambda: AbstractValue.Make(""),
            self._calc_next_state,
            prerequisites_of_calc=ticket,
        )
        self.DeclareStateOutputPort("replans", self._replans_index)
        self.DeclareVectorOutputPort(
            "restarts", 1, self._calc_restarts, prerequisites_of_calc=ticket
        )
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)

    @classmethod
    def FromDemonstrations(
        cls,
        task: TaskModel,
        demos: Demonstrations,
        weights: Weights,
        cost_model: CostModel | str = CostModel.PATH_LENGTH,
        period_s: float = HDS_PERIOD_S,
    ) -> EventPathPlanner:
        """Build the planner for a disposition from a task model and demonstrations."""
        planner, _ = plan_from_demonstrations(task, demos, weights, cost_model)
        return cls(planner, period_s=period_s)

    @property
    def policy(self) -> PlannerPolicy:
        """The decisions this system wraps (immutable during a simulation)."""
        return self._policy

    @property
    def planner(self) -> Planner:
        """The algorithm this system wraps (immutable during a simulation)."""
        return self._policy.planner

    @property
    def restart_after_s(self) -> float:
        """How long without progress before a restart, s (``inf``: never)."""
        return self._policy.params.restart_after_s

    @property
    def max_restarts(self) -> int:
        """At most this many restarts in a run."""
        return self._policy.params.max_restarts

    def _held(self, context: Context) -> PlannerState:
        return context.get_abstract_state(self._plan_index).get_value()

    def _stall_count(self, context: Context) -> int | None:
        """The ``stalls`` input as an int, ``None`` when it is not connected."""
        return int(self._stalls.Eval(context)[0]) if self._stalls.HasValue(context) else None

    def _initialize(self, context: Context, state: State) -> EventStatus:
        stalls = self._stall_count(context)
        held = self._policy.initial_state(
            context.get_time(), self._formation.Eval(context), 0 if stalls is None else stalls
        )
        state.get_mutable_abstract_state(self._plan_index).set_value(held)
        state.get_mutable_discrete_state(self._replans_index).set_value([0.0])
        return EventStatus.Succeeded()

    @timed_update
    def _update(self, context: Context, state: State) -> EventStatus:
        done = self._policy.step(
            self._held(context),
            context.get_time(),
            self._formation.Eval(context),
            self._stall_count(context),
        )
        if not done.changed:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._plan_index).set_value(done.state)
        if done.replanned:
            replans = context.get_discrete_state(self._replans_index).get_value()[0]
            state.get_mutable_discrete_state(self._replans_index).set_value([replans + 1.0])
        return EventStatus.Succeeded()

    def _calc_plan(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).plan)

    def _calc_event_path(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).plan.path)

    def _calc_restarts(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([float(self._held(context).restarts)])

    def _calc_next_state(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).plan.next_state or "")
