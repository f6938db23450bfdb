"""The Discrete Event Controller as a Drake LeafSystem: u(t) = φ(γ(k), σ(k))."""

from __future__ import annotations

import dataclasses as dc
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, EventStatus, LeafSystem, State

from hds_pbd.contact.formations import FormationCatalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.control.command import TaskCommand
from hds_pbd.control.synthesis import (
    EventCommand,
    FollowState,
    PathFollower,
    followed_velocity_command,
    geometric_command,
    local_geometric_command,
)
from hds_pbd.systems.periods import HDS_PERIOD_S

HEADWAY_POINTS = 2
"""Headway along a demonstrated path counts from this many of its points on (paths hold
about one point per mm): the nearest point of a robot standing still under the loop's
pose noise (0.5 mm) wanders by a point or so, and its furthest would creep on for ever."""

HOLD = TaskCommand()
"""The command without a plan: every axis velocity-controlled at rest."""

RELEASE = TaskCommand(selection=(0, 0, 1))
"""The command at the goal: x and y force-controlled at zero force, yaw held (the gripper
gives way, as if letting go, so the spring and the contacts settle the spindle)."""


@dataclass(frozen=True)
class DecState:
    """The abstract state of :class:`DiscreteEventController`.

    Attributes
    ----------
    command
        u(t) held until the next update.
    event
        The event commanded, ``()`` when holding.
    follow
        Where the path follower is on the event's demonstrated trajectory.
    step
        Which event of the plan is commanded: 0 for the plan's first; 1 once the first's
        motion was completed without the monitor seeing its event (assumed made).
    arrived_at
        When the commanded motion reached its end (NaN while under way), s.
    acting
        The event whose stored command is being executed: ``event``, or the one before it
        when no demonstration of ``event`` passes near the robot (the motion under way
        carries on).
    stalls
        How many times a commanded motion made no headway for ``stall_after_s`` with no
        event recognised and no further event to take as made.
    headway
        The furthest the follower has come on the current event: (path index, distance to
        the pursued end once past the path, m); and ``headway_at``, when it last got
        further (1 mm or more), s.
    stalled_in
        The formation in which the last stall was counted: no motion is carried on over a
        new event there (see ``reach_m``).
    home
        The formation at initialisation (where the robot started).
    trail
        The sensed poses (x m, y m, θ rad) since the robot last left ``home``, about one
        per ``trail_step_m`` of C-space travel, shape (n, 3): the way back home.
    retrace
        The command of the event back home while it is commanded (the trail reversed),
        else ``None``.
    smoothed
        The sensed pose (x, y, θ) low-pass filtered over ``trail_filter_s``, from which
        the trail is taken (raw poses would scatter points where the robot stands still),
        or ``None`` before the first finite pose.
    home_since
        When the robot's latest stay in ``home`` began (NaN while elsewhere), s.
    push
        ``(formation, event, gain)`` once the event's own demonstrated motion stalled in
        that formation: while the robot stays there making that event, its force set-points
        are ``gain`` times the demonstrated ones; ``()`` otherwise.
    """

    command: TaskCommand = HOLD
    event: tuple[str, str] | tuple[()] = ()
    follow: FollowState = FollowState()
    step: int = 0
    arrived_at: float = math.nan
    acting: tuple[str, str] | tuple[()] = ()
    stalls: int = 0
    headway: tuple[int, float] = (-1, math.inf)
    headway_at: float = math.nan
    stalled_in: str = ""
    home: str = ""
    trail: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), compare=False)
    retrace: EventCommand | None = field(default=None, compare=False)
    smoothed: np.ndarray | None = field(default=None, compare=False)
    home_since: float = math.nan
    push: tuple = ()

    def __copy__(self) -> DecState:
        return self

    def __deepcopy__(self, memo: dict) -> DecState:
        # Immutable: Drake copies abstract state at every update; sharing is safe.
        return self


def _same_time(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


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
    assume_after_s
        When the motion of the commanded event has reached its end and stood there this
        long (s) with no event recognised, the event is taken as made but missed by the
        monitor, and the plan's next event is commanded (never the goal itself). The
        planner is not told: it replans when the monitor sees where the robot is.
    reach_m
        A demonstrated event is commanded from its demonstrations only when one of them
        passes within this C-space distance (m) of the robot; until then, or until it is
        done, the motion under way carries on (an event shown only in another part of the
        task says nothing about how to make it here: a formation is entered early, say,
        at the start of the motion that the demonstrations made in the formation before).
        Off by default.
    stall_after_s
        When the steered motion has got no further for this long (s) with no event
        recognised and none left to take as made, it is a stall (see the ``stalls``
        output); the clock then starts again. An undemonstrated event's geometric motion
        stalls when its event has not come in twice this time.
    stall_push
        When the event's own demonstrated motion stalls, its force set-points are scaled by
        this, once per stall while the robot stays in that formation making that event (a
        person who is blocked pushes harder: a stiffer spindle or more friction than
        demonstrated needs more force to get past a contact), up to ``max_push`` times the
        demonstrated ones (1: never).
    max_push
        The largest scale of the demonstrated forces.
    undemonstrated
        How an event with no stored command is commanded: ``"witness"``, along the line
        between the two formations' witness poses
        (:func:`~hds_pbd.control.synthesis.geometric_command`); ``"local"``, from the
        contact geometry at the sensed pose each update
        (:func:`~hds_pbd.control.synthesis.local_geometric_command`).
        Either way, an event back to the formation the robot started in (the planner's
        restart, or the way out of a dead end) retraces the trail of sensed poses since
        the robot last left it.
    retrace_speed
        Speed along that trail, m/s.
    trail_step_m
        Spacing of the trail's poses, C-space m (yaw weighs by the follower's half length).
    trail_filter_s
        Time constant of the first-order filter of the sensed pose the trail is taken
        from, s (0: unfiltered).
    home_hold_s
        The trail starts afresh only once the start formation has been read this long, s:
        a moment's misread of no contact while in contact would otherwise start it in
        contact, and the way back would end there.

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
    ) -> None:
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"DiscreteEventController period_s must be > 0, got {period_s!r}")
        self._commands = dict(commands)
        self._catalogue = catalogue
        self._follower = follower or PathFollower()
        if not assume_after_s > 0:
            raise ValueError(
                f"DiscreteEventController assume_after_s must be > 0, got {assume_after_s!r}"
            )
        self._assume_after_s = float(assume_after_s)
        if not reach_m > 0:
            raise ValueError(f"DiscreteEventController reach_m must be > 0, got {reach_m!r}")
        self._reach_m = float(reach_m)
        if not stall_after_s > 0:
            raise ValueError(
                f"DiscreteEventController stall_after_s must be > 0, got {stall_after_s!r}"
            )
        self._stall_after_s = float(stall_after_s)
        if not (math.isfinite(stall_push) and stall_push >= 1.0):
            raise ValueError(
                f"DiscreteEventController stall_push must be finite and >= 1, got {stall_push!r}"
            )
        self._stall_push = float(stall_push)
        if not (math.isfinite(max_push) and max_push >= 1.0):
            raise ValueError(
                f"DiscreteEventController max_push must be finite and >= 1, got {max_push!r}"
            )
        self._max_push = float(max_push)
        if undemonstrated not in ("local", "witness"):
            raise ValueError(
                "DiscreteEventController undemonstrated must be 'local' or 'witness', "
                f"got {undemonstrated!r}"
            )
        self._local = undemonstrated == "local"
        if not retrace_speed > 0:
            raise ValueError(
                f"DiscreteEventController retrace_speed must be > 0, got {retrace_speed!r}"
            )
        self._retrace_speed = float(retrace_speed)
        if not trail_step_m > 0:
            raise ValueError(
                f"DiscreteEventController trail_step_m must be > 0, got {trail_step_m!r}"
            )
        self._trail_step_m = float(trail_step_m)
        if not trail_filter_s >= 0:
            raise ValueError(
                f"DiscreteEventController trail_filter_s must be >= 0, got {trail_filter_s!r}"
            )
        self._alpha = min(1.0, period_s / trail_filter_s) if trail_filter_s > 0 else 1.0
        if not home_hold_s >= 0:
            raise ValueError(
                f"DiscreteEventController home_hold_s must be >= 0, got {home_hold_s!r}"
            )
        self._home_hold_s = float(home_hold_s)
        self._trail_w = (1.0, 1.0, self._follower.half_length)
        self._trail_max = 5000
        self._fallback: dict[tuple[str, str], EventCommand] = {}
        self._geometry = TaskGeometry() if self._local else None
        self.compute_time_s = 0.0
        self._formation = self.DeclareAbstractInputPort("formation", AbstractValue.Make(""))
        self._path = self.DeclareAbstractInputPort("event_path", AbstractValue.Make(()))
        self._pose = self.DeclareVectorInputPort("spindle_pose", 4)
        self._state = self.DeclareAbstractState(AbstractValue.Make(DecState()))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._update)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._update)  # one update on request
        self.DeclareAbstractOutputPort(
            "command",
            lambda: AbstractValue.Make(HOLD),
            self._calc_command,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )
        self.DeclareAbstractOutputPort(
            "event",
            lambda: AbstractValue.Make(()),
            self._calc_event,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )
        self.DeclareVectorOutputPort(
            "stalls",
            1,
            self._calc_stalls,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )

    def command_for(self, source: str, target: str) -> EventCommand:
        """The stored command of ``source -> target``, or a geometric one (memoised)."""
        stored = self._commands.get((source, target))
        if stored is not None:
            return stored
        key = (source, target)
        if key not in self._fallback:  # a pure function of the key: a cache, not state
            self._fallback[key] = geometric_command(self._catalogue, source, target)
        return self._fallback[key]

    def _retrace_command(self, source: str, home: str, trail: np.ndarray) -> EventCommand:
        """The way back home: the trail of poses since the robot left it, reversed."""
        path = np.ascontiguousarray(trail[::-1])
        d = path[-1, :2] - path[-2, :2]
        norm = float(np.hypot(d[0], d[1]))
        approach = (float(d[0] / norm), float(d[1] / norm)) if norm > 1e-9 else (0.0, 0.0)
        return EventCommand(
            source=source,
            target=home,
            command=HOLD,
            demonstrated=False,
            aim=(float(path[-1, 0]), float(path[-1, 1]), float(path[-1, 2])),
            approach=approach,
            speed=self._retrace_speed,
            paths=(path,),
        )

    def _trail(
        self,
        held: DecState,
        home: str,
        current: str,
        pose: np.ndarray | None,
        at_home: float,
        point: tuple[float, float, float] | None,
    ) -> np.ndarray:
        """The trail with this update's pose: restarted once home has lasted
        ``home_hold_s`` (``at_home`` s so far), not extended on the way back, extended by a
        point once the pose is ``trail_step_m`` from the last one. ``point`` is ``pose`` as
        three floats, ``None`` unless ``pose`` is given and finite."""
        if point is None:
            return held.trail
        if current == home and at_home >= self._home_hold_s - 1e-12:
            return np.asarray(pose[:3], float).reshape(1, 3)
        trail = held.trail
        if held.retrace is not None:
            return trail
        if len(trail) == 0:
            return np.asarray(pose[:3], float).reshape(1, 3)
        # (pose - last) * trail_w, and its dot product (left to right), on floats.
        x, y, theta = trail[-1].tolist()
        d_x = point[0] - x
        d_y = point[1] - y
        d_theta = (point[2] - theta) * self._trail_w[2]
        if d_x * d_x + d_y * d_y + d_theta * d_theta < self._trail_step_m**2:
            return trail
        if len(trail) >= self._trail_max:
            trail = trail[1:]
        return np.vstack([trail, np.asarray(pose[:3], float).reshape(1, 3)])

    def _update(self, context: Context, state: State) -> EventStatus:
        start = time.perf_counter()
        current = self._formation.Eval(context)
        path = self._path.Eval(context)
        held: DecState = context.get_abstract_state(0).get_value()
        t = context.get_time()
        home = held.home or current
        pose = np.asarray(self._pose.Eval(context)) if self._pose.HasValue(context) else None
        # Whether the pose is given and finite (np.all(np.isfinite(pose)), on floats).
        finite = False
        if pose is not None:
            x, y, theta, depth = pose.tolist()
            isfinite = math.isfinite
            finite = isfinite(x) and isfinite(y) and isfinite(theta) and isfinite(depth)
        smoothed = held.smoothed
        point = None  # the filtered pose as floats, when finite
        if finite:
            if smoothed is None:
                smoothed = np.asarray(pose[:3], float)
                point = (x, y, theta)
            else:
                # smoothed + alpha * (p - smoothed), element by element.
                a = self._alpha
                s_x, s_y, s_theta = smoothed.tolist()
                point = (s_x + a * (x - s_x), s_y + a * (y - s_y), s_theta + a * (theta - s_theta))
                smoothed = np.array(point)
        elif smoothed is not None:
            point = tuple(smoothed.tolist())
        if point is not None and not (
            math.isfinite(point[0]) and math.isfinite(point[1]) and math.isfinite(point[2])
        ):
            point = None
        home_since = math.nan
        if current == home:
            home_since = held.home_since if not math.isnan(held.home_since) else t
        trail = self._trail(held, home, current, smoothed, t - home_since, point)
        value = self._decide(
            held, current, path, t, home, trail, pose, finite, smoothed, home_since
        )
        if (
            value.home != home
            or value.trail is not trail
            or value.smoothed is not smoothed
            or not _same_time(value.home_since, home_since)
        ):
            value = dc.replace(
                value, home=home, trail=trail, smoothed=smoothed, home_since=home_since
            )
        state.get_mutable_abstract_state(0).set_value(value)
        self.compute_time_s += time.perf_counter() - start
        return EventStatus.Succeeded()

    def _decide(
        self,
        held: DecState,
        current: str,
        path: tuple[str, ...],
        t: float,
        home: str,
        trail: np.ndarray,
        pose: np.ndarray | None,
        finite: bool,
        smoothed: np.ndarray | None,
        home_since: float,
    ) -> DecState:
        """This update's state; the main branch builds it whole (home, trail, filter) so
        that the common case needs no second copy in :meth:`_update`. ``finite``: whether
        ``pose`` is given and finite."""
        if len(path) == 1 and path[0] == current:
            value = DecState(command=RELEASE, stalls=held.stalls)
        elif len(path) < 2:
            value = DecState(stalls=held.stalls)
        elif path[0] != current:
            # The planner has not seen this formation yet (it updates at the same instants,
            # so it is a period behind): the motion under way goes on until it has.
            value = held
        else:
            # Still on the same plan from the same state: keep the step (an assumed event).
            same = bool(held.event) and held.step < len(path) - 1
            same = same and held.event == (path[held.step], path[held.step + 1])
            step = held.step if same else 0
            event = (path[step], path[step + 1])
            follow, arrived = (held.follow, held.arrived_at) if same else (FollowState(), math.nan)
            acting = held.acting if same else event
            # Back home (a restart, or out of a dead end): the way the robot came.
            homeward = event[1] == home and event[0] != home and len(trail) >= 2
            retrace = None
            if homeward:
                if same and held.acting == event and held.retrace is not None:
                    retrace = held.retrace
                else:  # a new motion along the trail (none was carried on over it)
                    retrace = self._retrace_command(event[0], home, trail)
                    follow, arrived = FollowState(), math.nan
                    same = False  # its headway starts afresh
                acting = event
            elif (
                not same
                and held.acting
                and held.retrace is None  # the way back home is never carried on
                and held.stalled_in != current
                and finite
                and self.command_for(*event).paths
                and self._follower.distance(self.command_for(*event), pose) > self._reach_m
            ):
                # No demonstration of this event passes near here (it was shown elsewhere
                # in the task): carry on with the motion under way.
                acting, follow, arrived = held.acting, held.follow, held.arrived_at
            elif (
                same
                and acting != event
                and finite
                and (
                    not math.isnan(held.arrived_at)
                    or self._follower.distance(self.command_for(*event), pose) <= self._reach_m
                )
            ):
                # The motion carried on has brought the robot within reach of where the
                # planned event was demonstrated (or is done): make it as it was shown.
                acting, follow, arrived = event, FollowState(), math.nan
                same = False  # a new motion: its headway starts afresh
            stored = retrace if retrace is not None else self.command_for(*acting)
            command = stored.command
            steered = False
            local = None
            if self._local and retrace is None and acting not in self._commands and finite:
                # Never demonstrated: from the contact geometry where the robot is.
                local = local_geometric_command(
                    self._catalogue, *acting, pose, geometry=self._geometry
                )
            if local is not None:
                command = local
            elif pose is not None and stored.aim is not None:
                if finite:
                    steered = True
                    # PathFollower.velocity and followed_command, on floats.
                    v, follow = self._follower.steer(stored, pose, follow)
                    command = followed_velocity_command(stored, *v)
                    if follow.final and follow.remaining < self._follower.slow_m:
                        arrived = t if math.isnan(arrived) else arrived
                    else:
                        arrived = math.nan
                else:
                    command = HOLD
            # Pushing harder where the event's demonstrated motion stalled.
            push = held.push if held.push[:2] == (current, acting) else ()
            if push and steered and push[2] != 1.0:
                command = dc.replace(command, force=tuple(f * push[2] for f in command.force))
            if (
                acting == event
                and not math.isnan(arrived)
                and t - arrived >= self._assume_after_s
                and step + 2 < len(path)
            ):
                # The motion that makes the event is done and nothing was seen: the monitor
                # may have missed a change below its resolution. Go on with the next event.
                step += 1
                event = acting = (path[step], path[step + 1])
                follow, arrived = FollowState(), math.nan
                same = False  # a new motion: its headway starts afresh
                command = self.command_for(*event).command
                retrace = None
            stalls, stalled_in = held.stalls, held.stalled_in
            headway, headway_at = (held.headway, held.headway_at) if same else ((-1, math.inf), t)
            if steered:
                if (
                    follow.index >= headway[0] + HEADWAY_POINTS
                    or follow.remaining < headway[1] - 1e-3
                ):
                    headway, headway_at = (follow.index, follow.remaining), t
                elif t - headway_at >= self._stall_after_s:
                    # Blocked, or done and waiting, and nothing came: the planned event failed
                    # here. Count it once (the clock restarts) for the planner to penalise.
                    stalls += 1
                    headway_at = t
                    stalled_in = current
                    if acting != event:
                        # The motion carried on is blocked: from now on, the planned
                        # event's own demonstrations (nothing is carried on any more).
                        acting, follow, arrived = event, FollowState(), math.nan
                        headway = (-1, math.inf)
                    else:
                        # The event's own demonstrated motion is blocked here: push harder.
                        gain = push[2] if push else 1.0
                        push = (current, event, min(gain * self._stall_push, self._max_push))
            elif local is not None and t - headway_at >= 2.0 * self._stall_after_s:
                # A geometric motion has no trajectory to measure headway on: twice the time.
                stalls += 1
                headway_at = t
            value = DecState(
                command,
                event,
                follow,
                step,
                arrived,
                acting,
                stalls,
                headway,
                headway_at,
                stalled_in,
                home,
                trail,
                retrace if acting == event else None,
                smoothed,
                home_since,
                push if push and push[1] == acting else (),
            )
        return value

    def _calc_command(self, context: Context, output: AbstractValue) -> None:
        output.set_value(context.get_abstract_state(0).get_value().command)

    def _calc_stalls(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector([float(context.get_abstract_state(0).get_value().stalls)])

    def _calc_event(self, context: Context, output: AbstractValue) -> None:
        output.set_value(context.get_abstract_state(0).get_value().event)
