"""The Discrete Event Controller as a Drake LeafSystem: u(t) = φ(γ(k), σ(k)).

The decisions are :meth:`hds_pbd.control.dec_policy.DecPolicy.step`, a pure step over a
frozen :class:`~hds_pbd.control.dec_policy.DecState`; this system only reads its ports,
calls the step and keeps the state in its Context.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem, State

from hds_pbd.contact.formations import FormationCatalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.control.dec_policy import HEADWAY_POINTS, HOLD, RELEASE, DecParams, DecPolicy, DecState
from hds_pbd.control.synthesis import EventCommand, PathFollower
from hds_pbd.systems.periods import HDS_PERIOD_S
from hds_pbd.systems.timing import timed_update

__all__ = ["HEADWAY_POINTS", "HOLD", "RELEASE", "DecState", "DiscreteEventController"]


class DiscreteEventController(LeafSystem):
    """Issues the stored command of the next event of the plan, steered from the sensed pose.

    Every ``period_s`` (and at initialisation) it reads the current formation, the plan and
    the sensed spindle pose, and holds u(t) until the next update: the command of the
    event ``formation -> next planned state``, its velocity axes steered along the
    trajectory by which the demonstrations made that event happen
    (:class:`~hds_pbd.control.synthesis.PathFollower`). A forced unrestricted update
    (``CalcForcedUnrestrictedUpdate``) runs the same update once.

    .. pydrake_system::

        name: DiscreteEventController
        input_ports:
        - formation
        - event_path
        - spindle_pose (optional)
        output_ports:
        - command
        - event
        - stalls

    Ports
    -----
    formation (input, abstract ``str``)
        The current formation γ(k) (from the Process Monitor).
    event_path (input, abstract ``tuple[str, ...]``)
        The planned states σ(k) from the current one to the goal (from the planner).
    spindle_pose (input, vector 4)
        Sensed spindle pose (x m, y m, θ rad, δ m). Left unconnected, the stored commands
        are issued unsteered.
    command (output, abstract :class:`~hds_pbd.control.command.TaskCommand`)
        u(t): the command of the event ``formation -> next planned state``; for an event
        with no stored command, one from the geometry (see ``undemonstrated``);
        :data:`RELEASE` at the goal; :data:`HOLD` without a plan. While the plan does not
        start at the current formation yet (the planner is a period behind the monitor),
        the previous command.
    event (output, abstract ``tuple[str, str]``)
        The event being commanded, ``()`` when holding.
    stalls (output, vector, shape (1,))
        The running count of stalls: a commanded motion that made no headway along its
        trajectory (nor past its end, towards the pursued point) for ``stall_after_s``
        without its event (nor one to take as made): blocked, or done and waiting.
        Connected to the Event Path Planner's ``stalls`` input, each one counts as a
        failure of the planned event, so that the planner penalises it and replans.

    State
    -----
    One abstract state, a :class:`DecState` (the command held, the stall clock, the trail).

    Parameters
    ----------
    commands
        Per-event commands, e.g. from
        :func:`~hds_pbd.control.synthesis.synthesise_commands`.
    catalogue
        The formations, for undemonstrated events' geometric commands.
    period_s
        Update period, s (default :data:`~hds_pbd.systems.periods.HDS_PERIOD_S`, the
        Process Monitor's rate).
    follower
        How to steer along the demonstrated trajectories (default
        :class:`~hds_pbd.control.synthesis.PathFollower` ()).
    assume_after_s, reach_m, stall_after_s, stall_push, max_push
        When an event is taken as made, where its demonstrations are followed from, when
        a motion has stalled and how much harder it then pushes: see
        :class:`~hds_pbd.control.dec_policy.DecParams` (checked once, there).
    undemonstrated, retrace_speed, trail_step_m, trail_filter_s, home_hold_s
        How an event with no stored command is commanded, and the trail of sensed poses
        retraced on the way back to the formation the robot started in: the same.
    compression_gain, compression_direction
        How much harder to push where the part's compliant element is compressed less
        than the demonstrator had it (N/m; 0: never), and the element's direction in the
        part frame: the same.
    goal_press
        What the robot does in the goal formation (0: let go; > 0: press this hard, N,
        along its contact normals): the same.
    geometry
        The task's contact geometry (default the spindle's): the constraint normals of
        the undemonstrated events' commands and the follower's yaw weight (its part's
        half-length), as :class:`~hds_pbd.control.dec_policy.DecPolicy`'s.

    Attributes
    ----------
    compute_time_s
        Wall time spent in this system's updates since construction, s (diagnostics, not
        state: it does not roll back with a context).
    """

    def __init__(
        self,
        commands: Mapping[tuple[str, str], EventCommand],
        catalogue: FormationCatalogue,
        *,
        period_s: float = HDS_PERIOD_S,
        follower: PathFollower | None = None,
        assume_after_s: float = 1.0,
        reach_m: float = math.inf,
        stall_after_s: float = 2.0,
        stall_push: float = 1.5,
        max_push: float = 3.0,
        undemonstrated: str = "witness",
        retrace_speed: float = 0.01,
        trail_step_m: float = 0.002,
        trail_filter_s: float = 0.05,
        home_hold_s: float = 0.2,
        compression_gain: float = 0.0,
        compression_direction: tuple[float, float] = (1.0, 0.0),
        goal_press: float = 0.0,
        geometry: TaskGeometry | None = None,
    ) -> None:
        super().__init__()
        params = DecParams(
            period_s=period_s,
            assume_after_s=assume_after_s,
            reach_m=reach_m,
            stall_after_s=stall_after_s,
            stall_push=stall_push,
            max_push=max_push,
            undemonstrated=undemonstrated,
            retrace_speed=retrace_speed,
            trail_step_m=trail_step_m,
            trail_filter_s=trail_filter_s,
            home_hold_s=home_hold_s,
            compression_gain=compression_gain,
            compression_direction=compression_direction,
            goal_press=goal_press,
        )
        self._policy = DecPolicy(commands, catalogue, params, follower, geometry)
        self.compute_time_s = 0.0
        self._formation = self.DeclareAbstractInputPort("formation", AbstractValue.Make(""))
        self._path = self.DeclareAbstractInputPort("event_path", AbstractValue.Make(()))
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        self._state = self.DeclareAbstractState(AbstractValue.Make(DecState()))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # one update on request
        ticket = {self.abstract_state_ticket(self._state)}
        self.DeclareAbstractOutputPort(
            "command",
            lambda: AbstractValue.Make(HOLD),
            self._calc_command,
            prerequisites_of_calc=ticket,
        )
        self.DeclareAbstractOutputPort(
            "event",
            lambda: AbstractValue.Make(()),
            self._calc_event,
            prerequisites_of_calc=ticket,
        )
        self.DeclareVectorOutputPort("stalls", 1, self._calc_stalls, prerequisites_of_calc=ticket)

    @property
    def policy(self) -> DecPolicy:
        """The decisions this system wraps (immutable during a simulation)."""
        return self._policy

    def command_for(self, source: str, target: str) -> EventCommand:
        """The stored command of ``source -> target``, or a geometric one (memoised); see
        :meth:`~hds_pbd.control.dec_policy.DecPolicy.command_for`."""
        return self._policy.command_for(source, target)

    @timed_update
    def _update(self, context: Context, state: State) -> EventStatus:
        pose = self._pose.Eval(context) if self._pose.HasValue(context) else None
        value = self._policy.step(
            context.get_abstract_state(self._state).get_value(),
            context.get_time(),
            self._formation.Eval(context),
            self._path.Eval(context),
            pose,
        )
        state.get_mutable_abstract_state(self._state).set_value(value)
        return EventStatus.Succeeded()

    def _held(self, context: Context) -> DecState:
        return context.get_abstract_state(self._state).get_value()

    def _calc_command(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).command)

    def _calc_stalls(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([float(self._held(context).stalls)])

    def _calc_event(self, context: Context, output: AbstractValue) -> None:
        output.set_value(self._held(context).event)
