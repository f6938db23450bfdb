"""The Discrete Event Controller's decisions: a pure step over a frozen state, no Drake.

u(t) = φ(γ(k), σ(k)): from the current formation γ(k), the plan σ(k) and the sensed pose,
the command of the event ``formation -> next planned state``, steered along the trajectory
by which the demonstrations made that event happen; with the bookkeeping around it (the
stall clock, the push gain, the event taken as made, the trail back home).

:meth:`DecPolicy.step` maps the :class:`DecState` of one update to the next. The LeafSystem
(:class:`hds_pbd.systems.discrete_event_controller.DiscreteEventController`) keeps that
state in its Context and only moves values between its ports and the step, as
:mod:`hds_pbd.contact.monitor_api` does for the Process Monitor.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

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
    press_command,
)

__all__ = [
    "HEADWAY_POINTS",
    "HOLD",
    "INTO_GOAL_MIN_SPEED",
    "RELEASE",
    "TRAIL_MAX",
    "DecParams",
    "DecPolicy",
    "DecState",
]

HEADWAY_POINTS = 2
"""Headway along a demonstrated path counts from this many of its points on (paths hold
about one point per mm): the nearest point of a robot standing still under the loop's
pose noise (0.5 mm) wanders by a point or so, and its furthest would creep on for ever."""

HOLD = TaskCommand()
"""The command without a plan: every axis velocity-controlled at rest."""

RELEASE = TaskCommand(selection=(0, 0, 1))
"""The command at the goal: x and y force-controlled at zero force, yaw held (the gripper
gives way, as if letting go, so the spring and the contacts settle the spindle)."""

INTO_GOAL_MIN_SPEED = 0.002
"""The least speed (m/s) along the goal's contact normal of a rigid part pushed into the goal
from a contact (:attr:`DecParams.goal_press`)."""

TRAIL_MAX = 5000
"""At most this many poses in the trail back home (the oldest are dropped)."""


def _positive(value: float) -> bool:
    return value > 0


def _non_negative(value: float) -> bool:
    return value >= 0


def _finite_gain(value: float) -> bool:
    return math.isfinite(value) and value >= 1.0


def _unit_pair(value: tuple) -> bool:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(x) and math.isfinite(y) and abs(math.hypot(x, y) - 1.0) < 1e-6


# (field, test, what the test asks), in the order the fields are checked.
_RULES = (
    ("period_s", _positive, "> 0"),
    ("assume_after_s", _positive, "> 0"),
    ("reach_m", _positive, "> 0"),
    ("stall_after_s", _positive, "> 0"),
    ("stall_push", _finite_gain, "finite and >= 1"),
    ("max_push", _finite_gain, "finite and >= 1"),
    ("undemonstrated", lambda v: v in ("local", "witness"), "'local' or 'witness'"),
    ("retrace_speed", _positive, "> 0"),
    ("trail_step_m", _positive, "> 0"),
    ("trail_filter_s", _non_negative, ">= 0"),
    ("home_hold_s", _non_negative, ">= 0"),
    ("compression_gain", lambda v: math.isfinite(v) and v >= 0, "finite and >= 0"),
    ("compression_direction", _unit_pair, "a unit vector (x, y)"),
    ("goal_press", lambda v: math.isfinite(v) and v >= 0, "finite and >= 0"),
)


@dataclass(frozen=True)
class DecParams:
    """The Discrete Event Controller's parameters, checked once when made.

    Attributes
    ----------
    period_s
        Update period, s (the trail's filter is discretised at it).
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
        ``inf``: off.
    stall_after_s
        When the steered motion has got no further for this long (s) with no event
        recognised and none left to take as made, it is a stall (counted in
        :attr:`DecState.stalls`); the clock then starts again. An undemonstrated event's
        geometric motion stalls when its event has not come in twice this time.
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
        (:func:`~hds_pbd.control.synthesis.local_geometric_command`). Either way, an event
        back to the formation the robot started in (the planner's restart, or the way out
        of a dead end) retraces the trail of sensed poses since the robot last left it.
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
    compression_gain
        Where the demonstrations pushed along the part's compliant element (the spindle's
        spring-loaded cap) and the sensed compression δ falls short of the demonstrated δ
        at the follower's point of the path, the push along it is raised by this times
        the shortfall, N/m (up to ``max_push`` times the demonstrated force): a spring
        stiffer than the demonstrator's needs more force for the same compression, and a
        person feels that and pushes harder. 0: off.
    compression_direction
        The unit direction (x, y) in the part frame in which the compliant element's
        vertices move as δ grows; the push that compresses it is along minus that,
        turned by the part's yaw.
    goal_press
        What the robot does in the goal formation: 0, let go (:data:`RELEASE`: the
        spindle's spring and its contacts settle it); > 0, press this hard (N) along the
        goal formation's contact normals at its witness pose, the other axes held at
        rest (:func:`~hds_pbd.control.synthesis.press_command`): a rigid part let go
        floats off its seat, and its contacts, whose forces the monitor reads, open.
        With ``goal_press`` > 0 and a goal whose contacts push along one direction (an
        insertion), an event into the goal made once the part has touched anything is
        also made compliant: velocity-controlled along that direction, at zero force
        across it and in yaw (a chamfer or a wall met on the way guides the part in, where
        the sensed pose, off by the fixtures' unknown offset, cannot). A goal held from
        two directions (a corner) has no axis to comply across: its events are steered as
        demonstrated.

    Raises
    ------
    ValueError
        Naming the first parameter out of range and its value.
    """

    period_s: float
    assume_after_s: float = 1.0
    reach_m: float = math.inf
    stall_after_s: float = 2.0
    stall_push: float = 1.5
    max_push: float = 3.0
    undemonstrated: str = "witness"
    retrace_speed: float = 0.01
    trail_step_m: float = 0.002
    trail_filter_s: float = 0.05
    home_hold_s: float = 0.2
    compression_gain: float = 0.0
    compression_direction: tuple[float, float] = (1.0, 0.0)
    goal_press: float = 0.0

    def __post_init__(self) -> None:
        for name, ok, rule in _RULES:
            value = getattr(self, name)
            if not ok(value):
                raise ValueError(f"DiscreteEventController {name} must be {rule}, got {value!r}")
            if name == "compression_direction":
                object.__setattr__(self, name, tuple(float(v) for v in value))
            elif name != "undemonstrated":
                object.__setattr__(self, name, float(value))

    @property
    def alpha(self) -> float:
        """The gain of the pose filter per update (1: unfiltered), dimensionless."""
        if self.trail_filter_s > 0:
            return min(1.0, self.period_s / self.trail_filter_s)
        return 1.0

    @property
    def local(self) -> bool:
        """Whether undemonstrated events are commanded from the local contact geometry."""
        return self.undemonstrated == "local"


@dataclass(frozen=True)
class DecState:
    """What the Discrete Event Controller holds from one update to the next.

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
        The sensed pose (x, y, θ) low-pass filtered over ``trail_filter_s``, shape (3,),
        from which the trail is taken (raw poses would scatter points where the robot
        stands still), or ``None`` before the first finite pose.
    home_since
        When the robot's latest stay in ``home`` began (NaN while elsewhere), s.
    push
        ``(formation, event, gain)`` once the event's own demonstrated motion stalled in
        that formation: while the robot stays there making that event, its force set-points
        are ``gain`` times the demonstrated ones; ``()`` otherwise.
    compliant
        Whether the part has touched anything since it last went back home: events into
        the goal are then made compliantly (see :attr:`DecParams.goal_press`).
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
    compliant: bool = False

    def __copy__(self) -> DecState:
        return self

    def __deepcopy__(self, memo: dict) -> DecState:
        # Immutable: Drake copies abstract state at every update; sharing is safe.
        return self


@dataclass(slots=True)
class _Draft:
    """The state being decided within one :meth:`DecPolicy.step` (never kept)."""

    step: int
    event: tuple[str, str]
    acting: tuple[str, str]
    follow: FollowState
    arrived: float
    same: bool  # the motion carried on from the last update (its headway goes on)
    retrace: EventCommand | None
    command: TaskCommand = HOLD
    steered: bool = False
    local: TaskCommand | None = None
    push: tuple = ()


def _same_time(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


class DecPolicy:
    """The Discrete Event Controller's decisions, as a step over :class:`DecState`.

    Parameters
    ----------
    commands
        Per-event commands, e.g. from
        :func:`~hds_pbd.control.synthesis.synthesise_commands`.
    catalogue
        The formations, for undemonstrated events' geometric commands.
    params
        The checked parameters.
    follower
        How to steer along the demonstrated trajectories (default
        :class:`~hds_pbd.control.synthesis.PathFollower` (), with ``geometry`` its
        part's half-length).
    geometry
        The task's contact geometry, whose constraint normals make the undemonstrated
        events' commands (default the spindle's).
    """

    def __init__(
        self,
        commands: Mapping[tuple[str, str], EventCommand],
        catalogue: FormationCatalogue,
        params: DecParams,
        follower: PathFollower | None = None,
        geometry: TaskGeometry | None = None,
    ) -> None:
        self._commands = dict(commands)
        self._catalogue = catalogue
        self._params = params
        if follower is None:
            follower = (
                PathFollower()
                if geometry is None
                else PathFollower(half_length=geometry.half_length)
            )
        self._follower = follower
        self._alpha = params.alpha
        self._yaw_weight = self._follower.half_length
        self._fallback: dict[tuple[str, str], EventCommand] = {}
        self._task_geometry = geometry
        self._goal: dict[str, TaskCommand] = {}
        self._geometry = (geometry or TaskGeometry()) if params.local else None

    @property
    def params(self) -> DecParams:
        """The parameters (immutable)."""
        return self._params

    def command_for(self, source: str, target: str) -> EventCommand:
        """The stored command of ``source -> target``, or a geometric one (memoised).

        Parameters
        ----------
        source, target
            The event's formations (state ids).

        Returns
        -------
        EventCommand
            The demonstrated command, else one along the line between the formations'
            witness poses (the same object at every call).
        """
        stored = self._commands.get((source, target))
        if stored is not None:
            return stored
        key = (source, target)
        if key not in self._fallback:  # a pure function of the key: a cache, not state
            self._fallback[key] = geometric_command(
                self._catalogue, source, target, geometry=self._task_geometry
            )
        return self._fallback[key]

    def _goal_command(self, goal: str) -> TaskCommand:
        """The command in the goal formation (:attr:`DecParams.goal_press`; memoised)."""
        if self._params.goal_press == 0:
            return RELEASE
        if goal not in self._goal:  # a pure function of the goal: a cache, not state
            self._goal[goal] = press_command(
                self._catalogue, goal, self._params.goal_press, geometry=self._task_geometry
            )
        return self._goal[goal]

    def step(
        self,
        held: DecState,
        t: float,
        formation: str,
        path: tuple[str, ...],
        pose: np.ndarray | None,
    ) -> DecState:
        """One update.

        Parameters
        ----------
        held
            The state after the previous update (:class:`DecState` () before the first).
        t
            Time of the update, s.
        formation
            The current formation γ(k).
        path
            The planned states σ(k) from the current one to the goal, ``()`` without a plan.
        pose
            Sensed spindle pose (x m, y m, θ rad, δ m), shape (4,); ``None`` when not sensed
            (the stored commands are then issued unsteered).

        Returns
        -------
        DecState
            The state to hold until the next update: :data:`RELEASE` at the goal,
            :data:`HOLD` without a plan, ``held``'s command while the plan does not start at
            ``formation`` yet (the planner is a period behind the monitor), else the command
            of the event ``formation -> next planned state``.
        """
        current = formation
        home = held.home or current
        pose = None if pose is None else np.asarray(pose)
        finite, smoothed, point = self._filtered(held.smoothed, pose)
        home_since = math.nan
        if current == home:
            home_since = held.home_since if not math.isnan(held.home_since) else t
        trail = self._trail(held, home, current, smoothed, t - home_since, point)
        if len(path) == 1 and path[0] == current:
            value = DecState(command=self._goal_command(current), stalls=held.stalls)
        elif len(path) < 2:
            value = DecState(stalls=held.stalls)
        elif path[0] != current:
            # The planner has not seen this formation yet (it updates at the same instants,
            # so it is a period behind): the motion under way goes on until it has.
            value = held
        else:
            fields = self._follow_plan(held, current, path, t, home, trail, pose, finite)
            return DecState(
                **fields, home=home, trail=trail, smoothed=smoothed, home_since=home_since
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
        return value

    def _filtered(
        self, smoothed: np.ndarray | None, pose: np.ndarray | None
    ) -> tuple[bool, np.ndarray | None, tuple[float, float, float] | None]:
        """Whether ``pose`` is given and finite; the filtered pose (3,) with it; and that as
        three floats when finite, else ``None``."""
        # np.all(np.isfinite(pose)), on floats.
        finite = False
        if pose is not None:
            x, y, theta, depth = pose.tolist()
            isfinite = math.isfinite
            finite = isfinite(x) and isfinite(y) and isfinite(theta) and isfinite(depth)
        point = None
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
        return finite, smoothed, point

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
        if current == home and at_home >= self._params.home_hold_s - 1e-12:
            return np.asarray(pose[:3], float).reshape(1, 3)
        trail = held.trail
        if held.retrace is not None:
            return trail
        if len(trail) == 0:
            return np.asarray(pose[:3], float).reshape(1, 3)
        # (pose - last) * (1, 1, half_length), and its dot product (left to right), on floats.
        x, y, theta = trail[-1].tolist()
        d_x = point[0] - x
        d_y = point[1] - y
        d_theta = (point[2] - theta) * self._yaw_weight
        if d_x * d_x + d_y * d_y + d_theta * d_theta < self._params.trail_step_m**2:
            return trail
        if len(trail) >= TRAIL_MAX:
            trail = trail[1:]
        return np.vstack([trail, np.asarray(pose[:3], float).reshape(1, 3)])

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
            speed=self._params.retrace_speed,
            paths=(path,),
        )

    def _follow_plan(
        self,
        held: DecState,
        current: str,
        path: tuple[str, ...],
        t: float,
        home: str,
        trail: np.ndarray,
        pose: np.ndarray | None,
        finite: bool,
    ) -> dict:
        """The fields of the state on a plan that starts at ``current`` (two states or
        more), all but ``home``, ``trail``, ``smoothed`` and ``home_since``."""
        d = self._motion(held, current, path, home, trail, pose, finite)
        # Into the goal compliantly once the part has touched anything on the way (a part
        # that bounced off a chamfer is not steered back onto it by a sensed pose that is
        # off the fixtures'); afresh after a way back home.
        touched = self._params.goal_press > 0 and d.retrace is None
        touched = touched and (held.compliant or bool(self._catalogue.by_id(current).primitives))
        into = touched and d.acting[1] == path[-1] and self._insertion(path[-1])
        self._steer(d, pose, finite, t, into, path[-1])
        # Pushing harder where the event's demonstrated motion stalled.
        d.push = held.push if held.push[:2] == (current, d.acting) else ()
        if d.push and d.steered and d.push[2] != 1.0:
            d.command = dc.replace(d.command, force=tuple(f * d.push[2] for f in d.command.force))
        if self._params.compression_gain > 0.0 and d.steered and d.retrace is None and finite:
            d.command = self._compressing(d, pose)
        self._assume_made(d, path, t)
        stalls, stalled_in, headway, headway_at = self._count_stalls(d, held, current, t)
        return dict(
            command=d.command,
            event=d.event,
            follow=d.follow,
            step=d.step,
            arrived_at=d.arrived,
            acting=d.acting,
            stalls=stalls,
            headway=headway,
            headway_at=headway_at,
            stalled_in=stalled_in,
            retrace=d.retrace if d.acting == d.event else None,
            push=d.push if d.push and d.push[1] == d.acting else (),
            compliant=touched,
        )

    def _motion(
        self,
        held: DecState,
        current: str,
        path: tuple[str, ...],
        home: str,
        trail: np.ndarray,
        pose: np.ndarray | None,
        finite: bool,
    ) -> _Draft:
        """Which event of the plan is commanded, and which event's motion makes it."""
        # Still on the same plan from the same state: keep the step (an assumed event).
        same = bool(held.event) and held.step < len(path) - 1
        same = same and held.event == (path[held.step], path[held.step + 1])
        step = held.step if same else 0
        event = (path[step], path[step + 1])
        if same:
            d = _Draft(step, event, held.acting, held.follow, held.arrived_at, True, None)
        else:
            d = _Draft(step, event, event, FollowState(), math.nan, False, None)
        reach_m = self._params.reach_m
        if event[1] == home and event[0] != home and len(trail) >= 2:
            # Back home (a restart, or out of a dead end): the way the robot came.
            if same and held.acting == event and held.retrace is not None:
                d.retrace = held.retrace
            else:  # a new motion along the trail (none was carried on over it)
                d.retrace = self._retrace_command(event[0], home, trail)
                d.follow, d.arrived, d.same = FollowState(), math.nan, False
            d.acting = event
        elif (
            not same
            and held.acting
            and held.retrace is None  # the way back home is never carried on
            and held.stalled_in != current
            and finite
            and self.command_for(*event).paths
            and self._follower.distance(self.command_for(*event), pose) > reach_m
        ):
            # No demonstration of this event passes near here (it was shown elsewhere in
            # the task): carry on with the motion under way.
            d.acting, d.follow, d.arrived = held.acting, held.follow, held.arrived_at
        elif (
            same
            and d.acting != event
            and finite
            and (
                not math.isnan(held.arrived_at)
                or self._follower.distance(self.command_for(*event), pose) <= reach_m
            )
        ):
            # The motion carried on has brought the robot within reach of where the planned
            # event was demonstrated (or is done): make it as it was shown.
            d.acting, d.follow, d.arrived, d.same = event, FollowState(), math.nan, False
        return d

    def _steer(
        self,
        d: _Draft,
        pose: np.ndarray | None,
        finite: bool,
        t: float,
        compliant: bool = False,
        goal: str = "",
    ) -> None:
        """The acting motion's command, steered along its trajectory from ``pose`` (into the
        goal from a contact, compliant across the goal's normals: see
        :attr:`DecParams.goal_press`)."""
        stored = d.retrace if d.retrace is not None else self.command_for(*d.acting)
        d.command = stored.command
        if self._params.local and d.retrace is None and d.acting not in self._commands and finite:
            # Never demonstrated: from the contact geometry where the robot is.
            d.local = local_geometric_command(
                self._catalogue, *d.acting, pose, geometry=self._geometry
            )
        if d.local is not None:
            d.command = d.local
        elif pose is not None and stored.aim is not None:
            if finite:
                d.steered = True
                v, d.follow = self._follower.steer(stored, pose, d.follow)
                d.command = followed_velocity_command(stored, *v)
                if compliant:
                    d.command = self._into_goal(goal, v)
                if d.follow.final and d.follow.remaining < self._follower.slow_m:
                    d.arrived = t if math.isnan(d.arrived) else d.arrived
                else:
                    d.arrived = math.nan
            else:
                d.command = HOLD

    def _insertion(self, goal: str) -> bool:
        """Whether the goal's contacts push along one direction only (an insertion: a hole's
        bottom, a slot's end), the one across which a part pushed in may comply; a goal
        held from two directions (a corner) has no such axis."""
        return self._goal_command(goal).selection[:2] == (0, 1)

    def _into_goal(self, goal: str, velocity: tuple[float, float, float]) -> TaskCommand:
        """Into the goal from a contact, compliant: velocity-controlled along the goal's
        main contact normal (the steered world ``velocity``'s part along it, at least
        :data:`INTO_GOAL_MIN_SPEED`), force-controlled at zero force across it (a chamfer or
        a wall the part meets on the way pushes it aside, onto the goal's axis), the yaw
        rate steered (see :attr:`DecParams.goal_press`)."""
        yaw = self._goal_command(goal).frame_yaw
        c, s = math.cos(yaw), math.sin(yaw)
        along = max(c * velocity[0] + s * velocity[1], INTO_GOAL_MIN_SPEED)
        return TaskCommand(selection=(1, 0, 0), velocity=(along, 0.0, 0.0), frame_yaw=yaw)

    def _compressing(self, d: _Draft, pose: np.ndarray) -> TaskCommand:
        """``d.command`` with its push along the compliant element raised by
        ``compression_gain`` times the compression short of the demonstrated one (see
        :class:`DecParams`); unchanged where the demonstration did not push along it or
        the compression is not short."""
        stored = self.command_for(*d.acting)
        follow = d.follow
        if not stored.compressions or follow.path < 0:
            return d.command
        shown = stored.compressions[follow.path]
        short = float(shown[min(follow.index, len(shown) - 1)]) - float(pose[3])
        if not short > 0.0:
            return d.command
        command = d.command
        # The push that compresses: minus the element's direction, turned by the part's yaw,
        # in the command's frame.
        ux, uy = self._params.compression_direction
        c, s = math.cos(float(pose[2])), math.sin(float(pose[2]))
        px, py = -(c * ux - s * uy), -(s * ux + c * uy)
        cf, sf = math.cos(command.frame_yaw), math.sin(command.frame_yaw)
        along = (cf * px + sf * py, -sf * px + cf * py)
        force = list(command.force)
        shown_push = sum(force[i] * along[i] for i in (0, 1) if command.selection[i] == 0)
        if not shown_push > 0.0:
            return command  # the demonstration did not push the element in
        extra = min(
            self._params.compression_gain * short,
            (self._params.max_push - 1.0) * shown_push,
        )
        for i in (0, 1):
            if command.selection[i] == 0:
                force[i] += extra * along[i]
        return dc.replace(command, force=tuple(force))

    def _assume_made(self, d: _Draft, path: tuple[str, ...], t: float) -> None:
        """On to the plan's next event once the motion making this one is done and has
        waited ``assume_after_s`` with nothing seen (never to the goal itself)."""
        if (
            d.acting == d.event
            and not math.isnan(d.arrived)
            and t - d.arrived >= self._params.assume_after_s
            and d.step + 2 < len(path)
        ):
            # The monitor may have missed a change below its resolution.
            d.step += 1
            d.event = d.acting = (path[d.step], path[d.step + 1])
            d.follow, d.arrived = FollowState(), math.nan
            d.same = False  # a new motion: its headway starts afresh
            d.command = self.command_for(*d.event).command
            d.retrace = None

    def _count_stalls(
        self, d: _Draft, held: DecState, current: str, t: float
    ) -> tuple[int, str, tuple[int, float], float]:
        """The stall count, where the last was, the headway and when it was last made; on
        a stall, a carried-on motion gives way to the event's own, which pushes harder."""
        stalls, stalled_in = held.stalls, held.stalled_in
        headway, headway_at = (held.headway, held.headway_at) if d.same else ((-1, math.inf), t)
        stall_after_s = self._params.stall_after_s
        if d.steered:
            follow = d.follow
            if follow.index >= headway[0] + HEADWAY_POINTS or follow.remaining < headway[1] - 1e-3:
                headway, headway_at = (follow.index, follow.remaining), t
            elif t - headway_at >= stall_after_s:
                # Blocked, or done and waiting, and nothing came: the planned event failed
                # here. Count it once (the clock restarts) for the planner to penalise.
                stalls += 1
                headway_at = t
                stalled_in = current
                if d.acting != d.event:
                    # The motion carried on is blocked: from now on, the planned event's own
                    # demonstrations (nothing is carried on any more).
                    d.acting, d.follow, d.arrived = d.event, FollowState(), math.nan
                    headway = (-1, math.inf)
                else:
                    # The event's own demonstrated motion is blocked here: push harder.
                    gain = d.push[2] if d.push else 1.0
                    push = min(gain * self._params.stall_push, self._params.max_push)
                    d.push = (current, d.event, push)
        elif d.local is not None and t - headway_at >= 2.0 * stall_after_s:
            # A geometric motion has no trajectory to measure headway on: twice the time.
            stalls += 1
            headway_at = t
        return stalls, stalled_in, headway, headway_at
