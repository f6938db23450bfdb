"""The Event Path Planner's decisions: a pure step over a frozen state, no Drake.

σ(k) = the least-cost event path from the current contact state γ(k) to the goal. At each
update :meth:`PlannerPolicy.step`

- keeps the plan while the contact state is the plan's current state,
- advances along the plan when the state becomes the plan's next state (an expected event),
- replans from the new state otherwise (an unexpected event, or a stall), counting the
  replan, with the failed event's cost raised once the failure is confirmed (a flicker of
  the monitor's reading is forgiven), back the way the robot came out of a dead end, and
  back home to start again when no progress is made.

The LeafSystem (:class:`hds_pbd.systems.event_path_planner.EventPathPlanner`) keeps the
:class:`PlannerState` in its Context and only moves values between its ports and the step.
"""

from __future__ import annotations

import dataclasses as dc
import math
from dataclasses import dataclass

from hds_pbd.planner import EventCost, NoPathError, Plan, Planner

__all__ = ["NO_PLAN", "PlannerParams", "PlannerPolicy", "PlannerState", "PlannerStep"]

NO_PLAN = Plan(path=(), cost=float("inf"))
"""The plan held when the goal cannot be reached from the current state."""


@dataclass(frozen=True)
class PlannerParams:
    """The Event Path Planner's parameters, checked once when made.

    Attributes
    ----------
    failure_factor
        Each time a planned event fails (is pre-empted by another one, or stalls), its cost
        is multiplied by this in every later plan (1: plans never change with experience),
        so that a robot that keeps failing one event tries another way.
    confirm_s
        A pre-empted event counts as failed only once the formation that pre-empted it has
        lasted this long, s (0: at once), or once its shorter pre-emptions add up to this
        long. The replan itself is immediate; a single flicker of the monitor's reading
        (there and back within ``confirm_s``) then costs no penalty.
    retreat
        From a formation of the task that has no way on to the goal (a dead end of the task
        graph, not an unknown state), plan back to the formation the robot came from and on
        from there (the event back is undemonstrated; it costs nothing in the plan, being
        the only way). Off: no plan.
    restart_after_s
        When no state nearer the goal (a lower cost-to-go, before failure penalties) than
        any reached since the robot left home has been reached for this long (s; the
        time at home does not count), plan back to the starting state (``home``: the
        state at initialisation) and on from there, as a person who gets nowhere backs out
        and tries again: the states passed on the way back are not failures, and progress
        is measured afresh once home. The event back home is undemonstrated (the Discrete
        Event Controller retraces the way the robot came). The failures counted so far are
        forgotten: a fresh attempt (what failed may have failed for where the supports
        were thought to be). A formation of the task with no plan from it, not even back
        the way the robot came, restarts at once. ``inf``: never.
    max_restarts
        At most this many restarts in a run.

    Raises
    ------
    ValueError
        Naming the first parameter out of range and its value.
    """

    failure_factor: float = 1.0
    confirm_s: float = 0.0
    retreat: bool = True
    restart_after_s: float = math.inf
    max_restarts: int = 2

    def __post_init__(self) -> None:
        if not self.failure_factor >= 1.0:
            raise ValueError(f"failure_factor must be >= 1, got {self.failure_factor!r}")
        if not self.confirm_s >= 0.0:
            raise ValueError(f"confirm_s must be >= 0, got {self.confirm_s!r}")
        if not self.restart_after_s > 0:
            raise ValueError(f"restart_after_s must be > 0, got {self.restart_after_s!r}")
        if not (isinstance(self.max_restarts, int) and self.max_restarts >= 0):
            raise ValueError(f"max_restarts must be an int >= 0, got {self.max_restarts!r}")
        for name in ("failure_factor", "confirm_s", "restart_after_s"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "retreat", bool(self.retreat))

    @property
    def restarts(self) -> bool:
        """Whether restarts are on (``restart_after_s`` finite)."""
        return self.restart_after_s < math.inf


@dataclass(frozen=True)
class PlannerState:
    """What the Event Path Planner holds from one update to the next.

    Attributes
    ----------
    current
        The contact state the plan was last made or advanced for.
    plan
        The plan from ``current`` (:data:`NO_PLAN` when the goal is unreachable from it).
    failures
        How often each planned event ``(from, to)`` failed (pre-empted by another event, or
        stalled), in first-failure order.
    stalls
        The last value of the ``stalls`` input acted on.
    pending
        A pre-emption not yet counted: ``((from, to), since)``, the planned event and when
        the formation that pre-empted it was entered (s); counted once that formation has
        lasted ``confirm_s``, dropped if it ends sooner. ``()`` when none.
    flickers
        Time (s) that formations have pre-empted each planned event ``(from, to)`` in
        pre-emptions that ended before ``confirm_s``: once it adds up to ``confirm_s``
        the event counts as failed (a flicker that keeps coming back is no flicker).
    home
        The contact state at initialisation (where the robot starts: no contact).
    homing
        Backing out to ``home`` after a restart; cleared once there.
    best, best_at
        The lowest cost-to-go (the disposition's own, before failure penalties) of a state
        reached since the robot last left home, and when it was reached (s); ``inf`` at
        home, so that the first state out counts as progress.
    restarts
        How many times the robot was sent back home to start again.
    """

    current: str = ""
    plan: Plan = NO_PLAN
    failures: tuple[tuple[tuple[str, str], int], ...] = ()
    stalls: int = 0
    pending: tuple = ()
    flickers: tuple[tuple[tuple[str, str], float], ...] = ()
    home: str = ""
    homing: bool = False
    best: float = math.inf
    best_at: float = 0.0
    restarts: int = 0

    def __copy__(self) -> PlannerState:
        return self

    def __deepcopy__(self, memo: dict) -> PlannerState:
        # Immutable: Drake copies abstract state at every update; sharing is safe.
        return self


@dataclass(frozen=True)
class PlannerStep:
    """What one :meth:`PlannerPolicy.step` decided.

    Attributes
    ----------
    state
        The state after the update (the one given, unchanged, when ``changed`` is false).
    changed
        Whether the update changed the state (else it did nothing).
    replanned
        Whether it made a new plan that counts as a replan.
    """

    state: PlannerState
    changed: bool = True
    replanned: bool = False


def _counted(failures: tuple, event: tuple[str, str]) -> tuple:
    """``failures`` with one more of ``event`` (first-failure order kept)."""
    counts = dict(failures)
    counts[event] = counts.get(event, 0) + 1
    return tuple(counts.items())


def _settled(held: PlannerState, current: str, t: float, confirm_s: float) -> tuple:
    """``(failures, pending, flickers)`` once the pending pre-emption is settled: counted
    if its formation has lasted ``confirm_s``; a flicker if it ended sooner (counted when
    the event's flickers add up to ``confirm_s``); still pending otherwise."""
    failures, pending, flickers = held.failures, held.pending, held.flickers
    if pending and current == held.current and t - pending[1] >= confirm_s - 1e-12:
        # It lasted: count it.
        failures, pending = _counted(failures, pending[0]), ()
        flickers = tuple(kv for kv in flickers if kv[0] != held.pending[0])
    elif pending and current != held.current:
        # The pre-empting formation ended too soon: a flicker, no failure, unless the
        # flickers of this event add up to ``confirm_s``.
        event = pending[0]
        total = dict(flickers).get(event, 0.0) + (t - pending[1])
        flickers = tuple(kv for kv in flickers if kv[0] != event)
        if total >= confirm_s - 1e-12:
            failures = _counted(failures, event)
        else:
            flickers = (*flickers, (event, total))
        pending = ()
    return failures, pending, flickers


class PlannerPolicy:
    """The Event Path Planner's decisions, as a step over :class:`PlannerState`.

    Parameters
    ----------
    planner
        The algorithm (see :class:`~hds_pbd.planner.Planner`), built once for a disposition.
    params
        The checked parameters.
    """

    def __init__(self, planner: Planner, params: PlannerParams) -> None:
        self._planner = planner
        self._params = params
        self._penalised: dict[tuple, Planner] = {}  # a cache: a pure function of the key

    @property
    def planner(self) -> Planner:
        """The algorithm (immutable)."""
        return self._planner

    @property
    def params(self) -> PlannerParams:
        """The parameters (immutable)."""
        return self._params

    def initial_state(self, t: float, formation: str, stalls: int = 0) -> PlannerState:
        """The first plan, from where the robot starts (its ``home``).

        Parameters
        ----------
        t
            Time of initialisation, s.
        formation
            The contact state γ(0).
        stalls
            The controller's stall count at initialisation.
        """
        return PlannerState(
            current=formation,
            plan=self._plan_from(formation),
            stalls=stalls,
            home=formation,
            best=math.inf,
            best_at=t,
        )

    def step(
        self, held: PlannerState, t: float, formation: str, stalls: int | None = None
    ) -> PlannerStep:
        """One update.

        Parameters
        ----------
        held
            The state after the previous update (from :meth:`initial_state` first).
        t
            Time of the update, s.
        formation
            The current contact state γ(k).
        stalls
            The controller's running stall count (each rise is a failure of the planned
            event); ``None`` when not connected (``held.stalls`` is kept).

        Returns
        -------
        PlannerStep
            The new state, whether it changed, and whether a replan was made.
        """
        current = formation
        stalls = held.stalls if stalls is None else stalls
        unchanged = PlannerStep(held, changed=False)
        if self._params.restarts and held.home:
            decided, held = self._restart_step(held, t, current, stalls)
            if decided is not None:
                return decided
        stalled = stalls > held.stalls
        failures, pending, flickers = _settled(held, current, t, self._params.confirm_s)
        if current == held.current and not stalled:
            if (failures, pending) == (held.failures, held.pending):
                return unchanged
            return PlannerStep(
                dc.replace(held, failures=failures, pending=pending, flickers=flickers)
            )
        plan = held.plan
        as_planned = current != held.current and len(plan.path) > 1 and current == plan.path[1]
        if as_planned and failures == held.failures:
            advanced = Plan(
                path=plan.path[1:], cost=plan.cost - plan.events[0].cost, events=plan.events[1:]
            )
            return PlannerStep(
                dc.replace(
                    held,
                    current=current,
                    plan=advanced,
                    stalls=stalls,
                    pending=pending,
                    flickers=flickers,
                )
            )
        # Off the plan (or on it, with a failure just counted: its costs have changed).
        if not as_planned and len(plan.path) > 1 and self._params.failure_factor != 1.0:
            failed = (held.current, plan.path[1])
            if stalled or self._params.confirm_s == 0.0:
                failures = _counted(failures, failed)
            else:
                pending = (failed, t)
        replanned = dc.replace(
            held,
            current=current,
            plan=self._plan_from(current, failures, came_from=held.current),
            failures=failures,
            stalls=stalls,
            pending=pending,
            flickers=flickers,
        )
        if not replanned.plan.path and self._may_restart(held, current):
            # A formation of the task with no way on, even back the way the robot came
            # (a dead end entered from another): start again from home rather than stop.
            replanned = self._restarted(replanned, current, t)
        return PlannerStep(replanned, replanned=True)

    def _planner_for(self, failures: tuple) -> Planner:
        if not failures or self._params.failure_factor == 1.0:
            return self._planner
        if failures not in self._penalised:
            factors = {event: self._params.failure_factor**count for event, count in failures}
            self._penalised[failures] = self._planner.with_factors(factors)
        return self._penalised[failures]

    def _plan_from(self, state: str, failures: tuple = (), came_from: str = "") -> Plan:
        try:
            return self._planner_for(failures).plan(state)
        except KeyError:
            return NO_PLAN
        except NoPathError:
            pass
        # A formation of the task with no way on to the goal (a dead end of the task
        # graph): back the way the robot came, then on from there.
        if not self._params.retreat or not came_from or came_from == state:
            return NO_PLAN
        back = self._plan_from(came_from, failures)
        if not back.path:
            return NO_PLAN
        undo = EventCost(source=state, target=came_from, cost=0.0, demonstrated=False)
        return Plan(path=(state, *back.path), cost=back.cost, events=(undo, *back.events))

    def _cost_to_go(self, state: str) -> float:
        try:
            return self._planner.cost_to_go(state)
        except KeyError:
            return math.inf

    def _homeward(self, state: str, home: str, failures: tuple) -> Plan:
        """Back to ``home`` (one undemonstrated event), then on from there."""
        rest = self._plan_from(home, failures)
        back = EventCost(source=state, target=home, cost=0.0, demonstrated=False)
        if not rest.path:
            return Plan(path=(state, home), cost=math.inf, events=(back,))
        return Plan(path=(state, *rest.path), cost=rest.cost, events=(back, *rest.events))

    def _restart_step(
        self, held: PlannerState, t: float, current: str, stalls: int
    ) -> tuple[PlannerStep | None, PlannerState]:
        """Restart bookkeeping: the step when it decided the update, else ``None`` and
        ``held`` with its progress brought up to date."""
        if held.homing:
            if current == held.home:
                # Home again: on from here, with progress measured afresh.
                home = dc.replace(
                    held,
                    current=current,
                    plan=self._plan_from(current, held.failures),
                    stalls=stalls,
                    pending=(),
                    homing=False,
                    best=math.inf,
                    best_at=t,
                )
                return PlannerStep(home), held
            if current != held.current or stalls > held.stalls:
                # On the way back: neither a failure nor progress; still homeward.
                plan = self._homeward(current, held.home, held.failures)
                homeward = dc.replace(held, current=current, plan=plan, stalls=stalls, pending=())
                return PlannerStep(homeward, replanned=True), held
            return PlannerStep(held, changed=False), held
        best, best_at = held.best, held.best_at
        if current == held.home:
            # At home nothing is lost by waiting (the approach through free space): the
            # clock runs from leaving it, and the first state out counts as progress.
            best, best_at = math.inf, t
        elif current != held.current:
            cost = self._cost_to_go(current)
            if cost < best - 1e-9:
                best, best_at = cost, t
        if (
            current != held.home
            and t - best_at >= self._params.restart_after_s - 1e-12
            and held.restarts < self._params.max_restarts
        ):
            restarted = self._restarted(dc.replace(held, stalls=stalls), current, t)
            return PlannerStep(restarted, replanned=True), held
        if best is held.best and best_at is held.best_at:
            return None, held  # no progress to record (the common case)
        return None, dc.replace(held, best=best, best_at=best_at)

    def _may_restart(self, held: PlannerState, current: str) -> bool:
        """Whether a restart from ``current`` is allowed: restarts on and left, a home to go
        to, and ``current`` a state of the task (an unknown one means a lost monitor)."""
        if not (self._params.restarts and held.home and current != held.home):
            return False
        if held.restarts >= self._params.max_restarts:
            return False
        try:
            self._planner.cost_to_go(current)
        except KeyError:
            return False
        return True

    def _restarted(self, held: PlannerState, current: str, t: float) -> PlannerState:
        """``held`` sent home to start again (failures forgotten, progress afresh)."""
        return dc.replace(
            held,
            current=current,
            plan=self._homeward(current, held.home, ()),
            failures=(),
            pending=(),
            flickers=(),
            homing=True,
            best=math.inf,
            best_at=t,
            restarts=held.restarts + 1,
        )
