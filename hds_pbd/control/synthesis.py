"""Per-event commands for the Discrete Event Controller, synthesised from demonstrations.

For each event i -> j the demonstrations show (seed 001 §4), the command u(t) that should
make it happen again is taken from the demonstrated trajectories of that event. The task
frame is turned (``frame_yaw``) so that its x axis lies along formation i's main contact
normal. A contact direction is force-controlled, with the contact force the demonstrator
kept, where the demonstrations held the spindle still along it (it is constrained: less
than ``still_m`` of travel over the segment) while loading it (more than ``loaded_n``);
every other axis is velocity-controlled with the demonstrator's velocity: its direction
and, scaled, its magnitude. Each command also keeps where the event happened (the median
pose at which j was entered, ``aim``) and the demonstrated speed, so that the Discrete
Event Controller can steer the velocity axes toward that pose from wherever the robot is
(:class:`PathFollower`), rather than replaying a direction blindly. An event never
demonstrated (exploration) gets a command from the two formations' geometry: move from a
pose of i toward a pose of j at a nominal speed, pressing lightly on i's contacts.

Plain Python: recordings and the formation catalogue in, :class:`EventCommand` out. Only the
sensed signals of a recording are read (pose and support forces), and the recognised state
sequence comes from a Process Monitor or, for analysis, the recording's ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hds_pbd.contact.formations import FormationCatalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.control.command import TaskCommand
from hds_pbd.interpreter import smoothed_poses
from hds_pbd.recording import Recording


@dataclass(frozen=True)
class EventCommand:
    """The command stored for one event.

    Attributes
    ----------
    source, target
        The event's prior and next formation ids.
    command
        u(t) to issue while in ``source`` with ``target`` next.
    demonstrated
        Whether it was synthesised from demonstrations (else from geometry).
    segments
        How many demonstrated segments it averages.
    duration_s
        Mean demonstrated time from entering ``source`` to entering ``target`` (NaN when
        not demonstrated).
    aim
        World pose (x m, y m, θ rad) at which ``target`` was entered (median over the
        segments), or ``None``: the command is then issued as it is.
    approach
        Unit world direction (x, y) of the demonstrated motion at the event, shape (2,):
        where to keep going once ``aim`` is reached and the event has not happened yet.
    speed
        Demonstrated speed toward the event (already scaled), m/s.
    paths
        The demonstrated trajectories of the event, each an array (n, 3) of world poses
        (x m, y m, θ rad) from entering ``source`` to entering ``target``, thinned to about
        one point per millimetre: what :class:`PathFollower` steers along.
    compressions
        The part's sensed compression δ (m) at every point of each path, one array (n,)
        per path (smoothed as the paths are), or ``()`` when not known: how far the
        demonstrator had compressed the compliant element there.
    """

    source: str
    target: str
    command: TaskCommand
    demonstrated: bool
    segments: int = 0
    duration_s: float = math.nan
    aim: tuple[float, float, float] | None = None
    approach: tuple[float, float] = (0.0, 0.0)
    speed: float = 0.0
    paths: tuple[np.ndarray, ...] = field(default=(), compare=False, repr=False)
    compressions: tuple[np.ndarray, ...] = field(default=(), compare=False, repr=False)


def contact_normals(
    geometry: TaskGeometry, pose: np.ndarray, primitives: Iterable[str]
) -> np.ndarray:
    """Directions of the forces a formation's contacts put on the supports, shape (n, 2)."""
    rows = [geometry.force_directions(np.asarray(pose, float), p)[0] for p in primitives]
    return np.array(rows).reshape(-1, 2)


def constraint_frame(normals: np.ndarray) -> tuple[float, int]:
    """Task-frame yaw (rad) along the main contact normal, and how many x, y axes it fixes.

    With no contact: yaw 0, no axis. With normals spanning one direction: that direction
    is the frame's x axis (force-controlled). Spanning the plane: both axes.
    """
    if normals.size == 0:
        return 0.0, 0
    mean = normals.mean(axis=0)
    if np.linalg.norm(mean) < 1e-9:
        mean = normals[0]
    yaw = math.atan2(mean[1], mean[0])
    rank = np.linalg.matrix_rank(normals, tol=0.2)  # cones ~11° apart count as one direction
    return yaw, min(int(rank), 2)


def _rotate(yaw: float, xy: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * xy[0] + s * xy[1], -s * xy[0] + c * xy[1]])


def _command(
    yaw: float,
    fixed: int | tuple[int, int],
    velocity_w: np.ndarray,
    omega: float,
    force_w: np.ndarray,
) -> TaskCommand:
    """A TaskCommand in the frame turned by ``yaw``.

    ``fixed`` is either how many of the frame's first axes are force-controlled, or the
    selection (1 = velocity) of its x and y axes.
    """
    v = _rotate(yaw, velocity_w)
    f = _rotate(yaw, force_w)
    if isinstance(fixed, tuple):
        selection = (int(fixed[0]), int(fixed[1]), 1)
    else:
        selection = (0 if fixed >= 1 else 1, 0 if fixed >= 2 else 1, 1)
    return TaskCommand(
        selection=selection,
        velocity=(float(v[0]), float(v[1]), float(omega)),
        force=(float(f[0]), float(f[1]), 0.0),
        frame_yaw=float(yaw),
    )


def event_segments(times: np.ndarray, labels: Sequence[str]) -> list[tuple[str, str, int, int]]:
    """``(source, target, first, last)`` sample ranges: in ``source`` until ``target``."""
    out = []
    start = 0
    for k in range(1, len(labels)):
        if labels[k] != labels[k - 1]:
            out.append((labels[k - 1], labels[k], start, k))
            start = k
    return out


def synthesise_commands(
    recordings: Sequence[Recording],
    catalogue: FormationCatalogue,
    *,
    labels: Sequence[Sequence[str]] | None = None,
    geometry: TaskGeometry | None = None,
    speed_scale: float = 1.0,
    tail_fraction: float = 0.5,
    still_m: float = 0.003,
    loaded_n: float = 0.5,
) -> dict[tuple[str, str], EventCommand]:
    """The command of every demonstrated event.

    Parameters
    ----------
    recordings
        Demonstrations (sensed pose and forces are read).
    catalogue
        The formations (for their primitives and poses).
    labels
        The recognised formation at every sample of each recording (from a Process
        Monitor); default each recording's ``truth``.
    speed_scale
        Multiplies the demonstrated speeds (a robot may go slower than a person).
    tail_fraction
        The last part of each segment whose motion is averaged (the part that makes the
        event happen), 0-1.
    still_m
        Travel along a contact direction (median over the segments, m) below which the
        direction counts as held still by the contact.
    loaded_n
        Mean force along a contact direction (N) above which it counts as loaded.
    """
    g = geometry or TaskGeometry()
    sums: dict[tuple[str, str], dict] = {}
    for n, rec in enumerate(recordings):
        lab = list(labels[n]) if labels is not None else rec.truth
        if lab is None:
            raise ValueError(f"recording {rec.source or n} has no labels and no truth")
        smooth = smoothed_poses(rec.times, rec.poses, 0.05)
        vel = np.gradient(smooth, rec.times, axis=0)
        for src, dst, a, b in event_segments(rec.times, lab):
            if b - a < 2:
                continue
            k0 = a + int((b - a) * (1.0 - tail_fraction))
            # The force on the fixtures: every load cell's (x, y), summed.
            force = rec.forces[a:b].reshape(b - a, -1, 2).mean(0).sum(0)
            acc = sums.setdefault(
                (src, dst),
                {"v": [], "w": [], "f": [], "t": [], "aim": [], "d": [], "s": [], "q": []},
            )
            acc["q"].append(smooth[k0, :4])
            acc["v"].append(vel[k0:b, :2].mean(0))
            acc["w"].append(float(vel[k0:b, 2].mean()))
            acc["f"].append(force)
            acc["t"].append(float(rec.times[b] - rec.times[a]))
            acc["aim"].append(smooth[b, :3])
            acc["d"].append(smooth[b, :2] - smooth[a, :2])
            travel = np.linalg.norm(np.diff(smooth[a : b + 1, :2], axis=0), axis=1).sum()
            acc["s"].append(travel / max(float(rec.times[b] - rec.times[a]), 1e-9))
            kept = thinned_indices(smooth[a : b + 1, :3], g.half_length)
            acc.setdefault("p", []).append(smooth[a : b + 1, :3][kept].copy())
            acc.setdefault("c", []).append(smooth[a : b + 1, 3][kept].copy())
    out: dict[tuple[str, str], EventCommand] = {}
    for (src, dst), acc in sums.items():
        formation = catalogue.by_id(src)
        # The contact directions where the demonstrations made the event (a support's
        # corner on the spindle's side turns with the spindle: the formation's witness
        # pose may be far from where it was shown).
        normals = contact_normals(g, np.median(acc["q"], axis=0), formation.primitives)
        yaw, fixed = constraint_frame(normals)
        v = speed_scale * np.mean(acc["v"], axis=0)
        w = speed_scale * float(np.mean(acc["w"]))
        f = np.mean(acc["f"], axis=0)
        # Which contact directions the demonstrations held still while loading.
        travel = np.abs([_rotate(yaw, d) for d in acc["d"]])
        travel = np.median(travel, axis=0)
        load = np.abs(_rotate(yaw, f))
        selection = tuple(
            0 if (axis < fixed and travel[axis] < still_m and load[axis] > loaded_n) else 1
            for axis in (0, 1)
        )
        speed = np.linalg.norm(v)
        out[(src, dst)] = EventCommand(
            source=src,
            target=dst,
            command=_command(yaw, selection, v, w, f),
            demonstrated=True,
            segments=len(acc["v"]),
            duration_s=float(np.mean(acc["t"])),
            aim=tuple(float(x) for x in np.median(acc["aim"], axis=0)),
            approach=tuple(float(x) for x in (v / speed if speed > 1e-9 else np.zeros(2))),
            speed=float(speed_scale * np.median(acc["s"])),
            paths=tuple(acc["p"]),
            compressions=tuple(acc["c"]),
        )
    return out


def thinned_indices(poses: np.ndarray, half_length: float, step_m: float = 0.001) -> list[int]:
    """Which of the poses (n, 3) to keep for about one per ``step_m`` of C-space travel
    (m; yaw weighs by ``half_length``, m), the ends kept: indices, ascending."""
    poses = np.asarray(poses, float)
    if len(poses) < 2:
        return list(range(len(poses)))
    w = np.array([1.0, 1.0, half_length])
    travel = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poses * w, axis=0), axis=1))])
    keep = [0]
    for k in range(1, len(poses) - 1):
        if travel[k] - travel[keep[-1]] >= step_m:
            keep.append(k)
    keep.append(len(poses) - 1)
    return keep


def thin_path(poses: np.ndarray, half_length: float, step_m: float = 0.001) -> np.ndarray:
    """Poses (n, 3) thinned to about one per ``step_m`` of C-space travel (ends kept)."""
    poses = np.asarray(poses, float)
    return poses[thinned_indices(poses, half_length, step_m)].copy()


@dataclass(frozen=True)
class FollowState:
    """Where a :class:`PathFollower` is: which demonstrated path, and how far along it.

    ``final`` is set once the pursuit has passed the path's end, and ``remaining`` is the
    C-space distance (m) to the point pursued then.
    """

    path: int = -1
    index: int = 0
    final: bool = False
    remaining: float = math.inf


class PathFollower:
    """Steers along an event's demonstrated trajectory from wherever the robot is.

    At the first call for an event it takes the demonstrated path that passes nearest
    the current pose, then pursues a point ``lookahead_m`` ahead of the nearest point on
    it (never moving back along it); past its end, that end pushed ``overshoot_m`` on
    along the path's last few millimetres (a contact-seeking move: the event may need a
    little more than the demonstration did where the world is not quite as it was).
    Distances are in C-space metres: yaw weighs by ``half_length``.

    Parameters
    ----------
    lookahead_m, overshoot_m, slow_m
        Pursuit distance ahead, push past the event pose, slow-down radius at the end, m.
    max_omega
        Bound on the yaw rate, rad/s.
    half_length
        Length that weighs yaw against translation, m.
    """

    def __init__(
        self,
        *,
        lookahead_m: float = 0.004,
        overshoot_m: float = 0.008,
        slow_m: float = 0.002,
        max_omega: float = 0.5,
        half_length: float = 0.05,
    ) -> None:
        self.lookahead_m = lookahead_m
        self.overshoot_m = overshoot_m
        self.slow_m = slow_m
        self.max_omega = max_omega
        self._w = np.array([1.0, 1.0, half_length])
        self._half_length = float(self._w[2])
        # Points searched ahead per update (paths hold ~1 point per mm of travel).
        self._window = max(8, int(math.ceil(4.0 * lookahead_m / 0.001)))
        # Per demonstrated path (by identity): its rows and segment lengths, see _geometry.
        self._paths: dict[int, list] = {}

    @property
    def half_length(self) -> float:
        """The length that weighs yaw against translation in C-space distances, m."""
        return self._half_length

    def _geometry(self, path: np.ndarray) -> list:
        """``[path, rows, segments, beyond]`` of a path, computed once per path object (the
        paths of an :class:`EventCommand` are never changed): its rows as lists of floats,
        the C-space length of each of its segments (the values of ``_row_norms`` of the
        scaled path's differences, row by row, as :meth:`_target` had them for a window)
        and :meth:`_beyond`'s point as floats with the (lookahead, overshoot) it was made
        with, or ``None`` until asked for."""
        entry = self._paths.get(id(path))
        if entry is None or entry[0] is not path:
            if len(self._paths) >= 256:  # e.g. many retraced trails: start afresh
                self._paths.clear()
            scaled = path * self._w
            segments = _row_norms(scaled[1:] - scaled[:-1]).tolist()  # as np.diff
            entry = self._paths[id(path)] = [path, path.tolist(), segments, None]
        return entry

    def _nearest(self, path: np.ndarray, pose: np.ndarray, start: int = 0) -> tuple[int, float]:
        r = (path[start:] - pose) * self._w
        d = _row_norms(r)
        k = int(d.argmin())
        return start + k, float(d[k])

    def distance(self, event: EventCommand, pose: np.ndarray) -> float:
        """C-space distance (m) from ``pose`` to the nearest demonstrated path of the event
        (infinite without paths)."""
        pose = np.asarray(pose, float)[:3]
        return min((self._nearest(p, pose)[1] for p in event.paths), default=math.inf)

    def target(
        self, event: EventCommand, pose: np.ndarray, state: FollowState
    ) -> tuple[np.ndarray, bool, FollowState]:
        """The pose to head for (3,), whether it is the final one, and the new state."""
        goal, final, path, index = self._target(event, np.asarray(pose, float)[:3], state)
        return goal, final, state if path is None else FollowState(path, index)

    def _target(
        self, event: EventCommand, pose: np.ndarray, state: FollowState
    ) -> tuple[np.ndarray, bool, int | None, int]:
        """:meth:`target` at ``pose`` (3,), with the new state as its (path, index); path
        ``None`` when the state is unchanged (no paths)."""
        goal, final, path, index = self._pursued(event, pose, state)
        return np.array(goal), final, path, index

    def _pursued(
        self, event: EventCommand, pose: np.ndarray, state: FollowState
    ) -> tuple[list[float] | tuple[float, ...], bool, int | None, int]:
        """:meth:`_target` with the pose to head for as three floats (not to be changed)."""
        if event.aim is None:
            raise ValueError(f"event {event.source}->{event.target} has no pose to steer to")
        if not event.paths:
            end = np.array(event.aim) + self.overshoot_m * np.array([*event.approach, 0.0])
            return end.tolist(), True, None, 0
        which, start = state.path, state.index
        if which < 0:
            which = min(
                range(len(event.paths)), key=lambda i: self._nearest(event.paths[i], pose)[1]
            )
            start = self._nearest(event.paths[which], pose)[0]
        path = event.paths[which]
        entry = self._geometry(path)
        # The paths are thinned to ~1 mm a point: a window of points ahead is enough.
        window = self._window
        k, _ = self._nearest(path[: start + window], pose, start)
        # The first point whose travel from the k-th reaches the lookahead: as the cumsum
        # of the window's segment lengths, searched (left) for ``lookahead_m``.
        lookahead = self.lookahead_m
        ahead = entry[2][k : k + window - 1]
        travel = 0.0
        for j, length in enumerate(ahead):
            travel += length
            if not travel < lookahead:
                return entry[1][k + 1 + j], False, which, k
        if k + window < len(path):  # more path beyond the window than the lookahead
            return entry[1][min(k + window, len(path) - 1)], False, which, k
        if entry[3] is None or entry[3][0] != (lookahead, self.overshoot_m):
            entry[3] = ((lookahead, self.overshoot_m), self._beyond(path, event).tolist())
        return entry[3][1], True, which, k

    def _beyond(self, path: np.ndarray, event: EventCommand) -> np.ndarray:
        """The path's end pushed ``overshoot_m`` on along its last few millimetres."""
        scaled = path[::-1] * self._w
        back = _row_norms(scaled[1:] - scaled[:-1]).cumsum()  # as np.diff
        i = min(int(back.searchsorted(self.lookahead_m)), len(path) - 2)
        if len(path) < 2:
            return np.array(event.aim) + self.overshoot_m * np.array([*event.approach, 0.0])
        d = (path[-1] - path[-2 - i]) * self._w
        norm = math.sqrt(d.dot(d))  # as np.linalg.norm of a vector
        if norm < 1e-9:
            return path[-1].copy()
        return path[-1] + self.overshoot_m * d / norm / self._w

    def velocity(
        self, event: EventCommand, pose: np.ndarray, state: FollowState
    ) -> tuple[np.ndarray, FollowState]:
        """World velocity set-point (vx m/s, vy m/s, ω rad/s) and the new state."""
        v, state = self.steer(event, pose, state)
        return np.array(v), state

    def steer(
        self, event: EventCommand, pose: np.ndarray, state: FollowState
    ) -> tuple[tuple[float, float, float], FollowState]:
        """:meth:`velocity` with the set-point as three floats: the same arithmetic,
        element by element, on Python floats (3-vectors cost NumPy more in dispatch than in
        arithmetic)."""
        pose = np.asarray(pose, float)[:3]
        goal, final, path, index = self._pursued(event, pose, state)
        if path is None:
            path, index = state.path, state.index
        x, y, theta = pose.tolist()
        e_x = goal[0] - x
        e_y = goal[1] - y
        e_theta = math.remainder(goal[2] - theta, 2.0 * math.pi)
        # C-space weights (1, 1, half_length); the norm as np.linalg.norm of a vector
        # (its dot product, summed left to right).
        w_theta = e_theta * self._half_length
        dist = math.sqrt(e_x * e_x + e_y * e_y + w_theta * w_theta)
        state = FollowState(path, index, final, dist)
        if dist < 1e-9:
            return (0.0, 0.0, 0.0), state
        speed = event.speed * (min(1.0, dist / self.slow_m) if final else 1.0)
        # As np.clip of the finite rate.
        omega = min(max(speed * e_theta / dist, -self.max_omega), self.max_omega)
        return (speed * e_x / dist, speed * e_y / dist, omega), state


def _row_norms(rows: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row, shape (n,): ``np.linalg.norm(rows, axis=1)``'s own
    arithmetic (the sum of squares along the row, then the root), without its dispatch."""
    return np.sqrt(np.add.reduce(rows * rows, axis=1))


def followed_command(event: EventCommand, velocity_world: np.ndarray) -> TaskCommand:
    """The event's command with its velocity axes set to ``velocity_world`` (3,)."""
    vx, vy, omega = (float(v) for v in velocity_world[:3])
    return followed_velocity_command(event, vx, vy, omega)


def followed_velocity_command(
    event: EventCommand, vx: float, vy: float, omega: float
) -> TaskCommand:
    """:func:`followed_command` of the world velocity given as floats (``vx`` m/s, ``vy``
    m/s, ``omega`` rad/s), e.g. from :meth:`PathFollower.steer`: no array in between."""
    c = event.command
    yaw = c.frame_yaw
    cos, sin = math.cos(yaw), math.sin(yaw)
    # _rotate's arithmetic, on floats.
    selection = c.selection
    return c.with_velocity(
        (
            cos * vx + sin * vy if selection[0] else 0.0,
            -sin * vx + cos * vy if selection[1] else 0.0,
            omega,
        )
    )


def geometric_command(
    catalogue: FormationCatalogue,
    source: str,
    target: str,
    *,
    geometry: TaskGeometry | None = None,
    speed: float = 0.01,
    press: float = 2.0,
) -> EventCommand:
    """A command for an undemonstrated event, from the two formations' witness poses.

    Moves along the straight line from ``source``'s pose to ``target``'s at ``speed``
    (m/s in x, y, with θ in proportion), pressing ``press`` N on ``source``'s contacts.
    """
    g = geometry or TaskGeometry()
    a, b = catalogue.by_id(source), catalogue.by_id(target)
    qa, qb = np.array(a.witness), np.array(b.witness)
    d = qb[:3] - qa[:3]
    span = math.hypot(d[0], d[1]) + abs(d[2]) * g.half_length
    step = d / span * speed if span > 1e-9 else np.zeros(3)
    normals = contact_normals(g, qa, a.primitives)
    yaw, fixed = constraint_frame(normals)
    force = (
        normals.mean(0) / max(np.linalg.norm(normals.mean(0)), 1e-9) * press
        if (normals.size)
        else np.zeros(2)
    )
    direction = d[:2] / max(math.hypot(d[0], d[1]), 1e-9)
    return EventCommand(
        source=source,
        target=target,
        command=_command(yaw, fixed, step[:2], float(step[2]), force),
        demonstrated=False,
        aim=(float(qb[0]), float(qb[1]), float(qb[2])),
        approach=(float(direction[0]), float(direction[1])),
        speed=float(speed),
    )


def press_command(
    catalogue: FormationCatalogue,
    formation: str,
    press: float,
    *,
    geometry: TaskGeometry | None = None,
) -> TaskCommand:
    """Hold a formation's contacts closed: press ``press`` N along its contact normals.

    The normals are those of the formation's primitives at its witness pose
    (:func:`contact_normals`); the axes they span are force-controlled at ``press`` N
    along their mean (the push on the fixtures), the others and the yaw held at rest
    (:func:`constraint_frame`). A formation without contacts gets every axis at rest.

    Parameters
    ----------
    catalogue
        The formations.
    formation
        The formation's id.
    press
        The push, N; >= 0.
    geometry
        The task's contact geometry (default the spindle's).

    Returns
    -------
    TaskCommand
        In the frame of the main contact normal.
    """
    g = geometry or TaskGeometry()
    f = catalogue.by_id(formation)
    normals = contact_normals(g, np.array(f.witness), f.primitives)
    yaw, fixed = constraint_frame(normals)
    if normals.size:
        mean = normals.mean(0)
        force = mean / max(float(np.linalg.norm(mean)), 1e-9) * float(press)
    else:
        force = np.zeros(2)
    return _command(yaw, fixed, np.zeros(2), 0.0, force)


def local_geometric_command(
    catalogue: FormationCatalogue,
    source: str,
    target: str,
    pose: Sequence[float],
    *,
    geometry: TaskGeometry | None = None,
    speed: float = 0.005,
    press: float = 2.0,
) -> TaskCommand | None:
    """A command for an undemonstrated event from the contact geometry at the sensed pose.

    The event adds some primitives to ``source``'s, removes some, and keeps the rest
    (against ``target``'s member set nearest ``source``'s). The velocity in (x, y, θ) is
    the least-squares one that closes each added primitive's gap and opens each removed
    one's at one unit rate, and changes the kept ones' distances as little as possible
    (half the weight), from the distances' Jacobian at ``pose``; it is scaled to ``speed``
    (m/s, yaw weighed by the spindle's half-length). The kept contacts are pressed with
    ``press`` N along their mean normal, their directions force-controlled.

    Parameters
    ----------
    catalogue
        The formations.
    source, target
        The event's formations.
    pose
        Sensed spindle pose (x m, y m, θ rad, δ m), shape (4,).

    Returns
    -------
    TaskCommand or None
        ``None`` where the geometry gives no direction (no primitive changes, or the
        Jacobian's rows cancel).
    """
    g = geometry or TaskGeometry()
    a = set(catalogue.by_id(source).primitives)
    form_b = catalogue.by_id(target)
    members = [set(m) for m in (form_b.members or (form_b.primitives,))]
    b = min(members, key=lambda m: (len(m ^ a), sorted(m)))
    added, removed, kept = sorted(b - a), sorted(a - b), sorted(a & b)
    changed = [p for p in (*added, *removed) if p in g.index]
    if not changed:
        return None
    held = [p for p in kept if p in g.index]
    q = np.asarray(pose, dtype=float)[:4]
    rows = np.array([g.index[p] for p in (*changed, *held)])
    scale = np.array([1.0, 1.0, g.half_length])
    jac = g.jacobian(q, rows)[:, :3] / scale  # per C-space metre (yaw as arc length)
    rate = np.array([-1.0 if p in added else 1.0 for p in changed] + [0.0] * len(held))
    weight = np.array([1.0] * len(changed) + [0.5] * len(held))
    u, *_ = np.linalg.lstsq(jac * weight[:, None], rate * weight, rcond=None)
    norm = float(np.linalg.norm(u))
    if not norm > 1e-9:
        return None
    v = u / norm * speed * np.array([1.0, 1.0, 1.0 / g.half_length])
    normals = contact_normals(g, q, held)
    yaw, fixed = constraint_frame(normals)
    force = np.zeros(2)
    if normals.size:
        mean = normals.mean(0)
        force = mean / max(float(np.linalg.norm(mean)), 1e-9) * press
    return _command(yaw, fixed, v[:2], float(v[2]), force)


def command_table(commands: Mapping[tuple[str, str], EventCommand]) -> list[dict]:
    """One JSON-ready row per event command (for reports and the DEC's config)."""
    rows = []
    for (src, dst), ec in sorted(commands.items(), key=lambda kv: (int(kv[0][0]), int(kv[0][1]))):
        c = ec.command
        rows.append(
            {
                "from": src,
                "to": dst,
                "demonstrated": ec.demonstrated,
                "segments": ec.segments,
                "duration_s": ec.duration_s,
                "selection": list(c.selection),
                "velocity": list(c.velocity),
                "force": list(c.force),
                "frame_yaw": c.frame_yaw,
                "aim": None if ec.aim is None else list(ec.aim),
                "speed": ec.speed,
            }
        )
    return rows
