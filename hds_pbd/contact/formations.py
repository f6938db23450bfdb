"""Contact formations of a planar task: enumeration, dof, neighbours, the task model.

A contact formation is the set of active contact primitives (see
:mod:`hds_pbd.contact.geometry`). The reachable formations are found by sampling the
configuration space near contact: seeds are projected (Gauss-Newton on the primitives'
signed distances) onto single contacts; each formation found is grown by adding one nearby
primitive at a time and projecting again, from several witness poses spread over the
formation. A projection counts only where the part does not penetrate a fixture, every
contact point lies on its edge and the pose lies in the task model's region (the part's
origin and yaw; the seeds draw their yaw from its range). Degenerate vertex-vertex
contacts (a vertex on two edges at once, or a vertex on an edge's end point) are left out.
δ stays 0 unless the compliant element is in contact (for the spindle: only a contact on
the head compresses the spring).

The goal. The formation at the task model's goal pose is the goal state, and so is every
formation that touches each fixture edge and corner the goal pose's formation touches and
has a witness within the goal's tolerance of the goal pose (:meth:`TaskGeometry.at_goal`):
the part rests on the same faces as at the goal pose, near enough to it. (A pose within
the tolerance alone is not enough: a formation that holds one is not the goal when it
does not rest on the goal's faces, such as the spindle's head on its floor with the tail
free in the right rebate.) They are merged into one state, labelled ``seated``.

Formation ids: ``1`` the goal (``seated``), ``2`` no contact, then ``3, 4, ...`` in the
order of (number of primitives, label); :func:`keep_ids` merges a new enumeration into an
earlier catalogue, keeping its ids.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from hds_pbd.contact.geometry import TaskGeometry, constraint_dof
from hds_pbd.task import State, TaskModel
from hds_pbd.task_model import model_error

SEATED_ID = "1"
NO_CONTACT_ID = "2"


@dataclass(frozen=True)
class Formation:
    """One contact formation.

    Attributes
    ----------
    id
        Stable id (see the module docstring).
    primitives
        Its primitives' labels, sorted; ``()`` for no contact. For the goal state
        (``seated``), those of the goal pose's formation.
    label
        ``"a-7+c-3"``, ``"no contact"`` or ``"seated"``.
    dof
        Task dof (4) minus the rank of the constraint Jacobian of its primitives.
    witness
        A pose in the formation (x m, y m, θ rad, δ m); for the goal state, one within the
        goal's tolerance.
    members
        For the seated state, the primitive sets merged into it; else ``(primitives,)``.
    """

    id: str
    primitives: tuple[str, ...]
    label: str
    dof: int
    witness: tuple[float, float, float, float]
    members: tuple[tuple[str, ...], ...] = ()


@dataclass(frozen=True)
class FormationCatalogue:
    """Every reachable formation and the events between neighbours.

    Attributes
    ----------
    formations
        In id order.
    events
        ``(from_id, to_id)`` pairs of neighbouring formations (one primitive added or
        removed), both directions.
    tol
        Contact tolerance used, m.
    """

    formations: tuple[Formation, ...]
    events: tuple[tuple[str, str], ...]
    tol: float = 1e-5
    _by_set: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for f in self.formations:
            for m in f.members or (f.primitives,):
                self._by_set[frozenset(m)] = f.id

    def by_id(self, fid: str) -> Formation:
        """The formation with id ``fid``."""
        for f in self.formations:
            if f.id == fid:
                return f
        raise KeyError(f"no formation {fid!r}")

    def lookup(self, primitives: Iterable[str]) -> str | None:
        """The id of the formation with exactly these primitives (``None`` if unknown)."""
        return self._by_set.get(frozenset(primitives))

    def to_task(self) -> TaskModel:
        """The task model: every formation with its dof, start 2, goal 1, the events.

        Its task dof is the no-contact formation's dof (4 with a compliant element, else 3).
        """
        states = {f.id: State(id=f.id, dof=f.dof, label=f.label) for f in self.formations}
        return TaskModel(
            task_dof=self.by_id(NO_CONTACT_ID).dof,
            start=NO_CONTACT_ID,
            goal=SEATED_ID,
            states=states,
            transitions=self.events,
            source="contact formations",
        )


EDGE_END_MARGIN = 1e-3
"""A contact point this close to an edge's end (as a fraction of the edge, 0-1) is at a
corner: the formation there is degenerate (a vertex-vertex contact)."""

PROJECTION_CONVERGED_M = 1e-10
"""The projector stops once every primitive's distance is below this, m."""

PROJECTION_ACCEPT_M = 1e-8
"""A projected pose is accepted only when every primitive's distance is below this, m."""


def _degenerate(geometry: TaskGeometry, rows: list[int], s: np.ndarray) -> bool:
    seen_vertices: set[tuple[str, int]] = set()
    for r in rows:
        p = geometry.primitives[r]
        key = ("spindle" if p.kind == "VE" else "support", p.vertex)
        if key in seen_vertices:
            return True
        seen_vertices.add(key)
    return bool(np.any((s[rows] < EDGE_END_MARGIN) | (s[rows] > 1 - EDGE_END_MARGIN)))


class Projector:
    """Gauss-Newton projection of a pose onto the contact of a set of primitives.

    Shared by the formation enumeration and the learned monitor's synthetic training set.
    ``project(q0, rows)`` takes Gauss-Newton steps from ``q0`` to a pose (x, y, θ, δ) at
    which every primitive of ``rows`` is in contact, and returns it, or ``None`` when no
    such pose is found (no convergence, a step out of the region's yaw range, off an
    edge, a degenerate contact).
    """

    def __init__(self, geometry: TaskGeometry, tol: float) -> None:
        self.g = geometry
        self.tol = tol
        self.yaw_range = geometry.region.yaw

    def project(self, q0: np.ndarray, rows: list[int], iters: int = 25) -> np.ndarray | None:
        g = self.g
        free_delta = any(g.primitives[r].involves_head for r in rows)
        q = np.array(q0, dtype=float)
        if not free_delta:
            q[3] = 0.0
        idx = np.array(rows)
        yaw_lo, yaw_hi = self.yaw_range
        for _ in range(iters):
            d, _ = g.distances(q)
            err = d[idx]
            if np.max(np.abs(err)) < PROJECTION_CONVERGED_M:
                break
            jac = g.jacobian(q, idx)
            if not free_delta:
                jac[:, 3] = 0.0
            step, *_ = np.linalg.lstsq(jac, -err, rcond=None)
            q = q + step
            q[3] = min(max(q[3], 0.0), g.cap_travel) if free_delta else 0.0
            if not yaw_lo <= q[2] <= yaw_hi or not np.all(np.isfinite(q)):
                return None
        d, s = g.distances(q)
        if np.max(np.abs(d[idx])) > PROJECTION_ACCEPT_M:
            return None
        if np.any((s[idx] < 0) | (s[idx] > 1)):
            return None
        if _degenerate(g, rows, s):
            return None
        if g.penetration(q) > self.tol:
            return None
        return q

    def active_rows(self, q: np.ndarray) -> list[int]:
        return [int(i) for i in np.flatnonzero(self.g.active(q, tol=self.tol))]


def enumerate_formations(
    geometry: TaskGeometry | None = None,
    *,
    n_seeds: int = 200,
    witnesses: int = 6,
    grow_radius: float = 0.04,
    tol: float = 1e-5,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> FormationCatalogue:
    """Find the reachable contact formations by sampling near contact.

    Parameters
    ----------
    geometry
        The task geometry (default: the bundled spindle task's).
    n_seeds
        Random poses made per primitive (orientation and contact point drawn at random).
    witnesses
        Poses kept per formation to grow it from.
    grow_radius
        A primitive is tried for addition when its signed distance at a witness is below
        this, m.
    tol
        Contact tolerance, m.
    seed
        Random seed (the enumeration is deterministic for a given seed).
    progress
        Called with a short status line now and then: the formations found after each
        quarter of the primitives is seeded and after every 25 formations grown.

    Raises
    ------
    InputError
        When the task model's goal pose is no valid contact formation (no contact, a
        penetration, a degenerate contact, outside the region), naming the model file,
        the line of ``goal.pose`` and its value.
    """
    g = geometry or TaskGeometry()
    _check_goal(g, tol)
    rng = np.random.default_rng(seed)
    proj = Projector(g, tol)
    found: dict[frozenset, list[np.ndarray]] = {}
    adjacency: set[tuple[frozenset, frozenset]] = set()

    in_region = g.in_region
    report_every = max(1, math.ceil(len(g.primitives) / 4))

    def record(q: np.ndarray) -> frozenset | None:
        if not in_region(q):
            return None
        rows = proj.active_rows(q)
        d, s = g.distances(q)
        if rows and _degenerate(g, rows, s):
            return None
        key = frozenset(g.primitives[r].label for r in rows)
        w = found.setdefault(key, [])
        if len(w) < witnesses and all(np.linalg.norm(q - o) > 2e-3 for o in w):
            w.append(q)
        return key

    # Seeds: every primitive made exactly, at random orientations and contact points.
    for r, prim in enumerate(g.primitives):
        q = _place(g, prim, n_seeds, rng)
        ok = (g.penetration(q) <= tol) & in_region(q)
        for p in q[ok]:
            key = record(p)
            if key is not None and len(key) == 1:
                adjacency.add((frozenset(), key))
        if progress and ((r + 1) % report_every == 0 or r + 1 == len(g.primitives)):
            progress(f"seeded {r + 1}/{len(g.primitives)} primitives: {len(found)} formations")

    # The goal pose's formation (checked above to be a valid one).
    record(np.array(g.goal_pose, dtype=float))

    frontier = [key for key in found if key]
    done: set[frozenset] = set()
    while frontier:
        key = frontier.pop()
        if key in done:
            continue
        done.add(key)
        rows = [g.index[label] for label in sorted(key)]
        # Spread the witnesses: slide within the formation from random perturbations.
        base = list(found[key])
        for q in base:
            for _ in range(3):
                jitter = rng.normal(0, [0.006, 0.006, 0.08, 0.004])
                p = proj.project(q + jitter, rows)
                if (
                    p is not None
                    and frozenset(g.primitives[r].label for r in proj.active_rows(p)) == key
                ):
                    record(p)
        for q in list(found[key]):
            d, _ = g.distances(q)
            for r in np.flatnonzero((d < grow_radius) & (d > tol)):
                p = proj.project(q, rows + [int(r)])
                if p is None:
                    continue
                new = record(p)
                if new is None or new == key:
                    continue
                if key | {g.primitives[int(r)].label} <= new:
                    adjacency.add((key, new))  # the added contact (with any it forces)
                if new not in done:
                    frontier.append(new)
        if progress and len(done) % 25 == 0:
            progress(f"grown {len(done)} formations, {len(found)} found")
    if progress:
        progress(f"grown {len(done)} formations, {len(found)} found: done")
    return _catalogue(g, found, adjacency, tol)


def _check_goal(g: TaskGeometry, tol: float) -> None:
    """Raise :class:`InputError` at ``goal.pose`` unless it is a valid contact formation."""
    q = np.array(g.goal_pose, dtype=float)

    def fail(why: str) -> None:
        raise model_error(g.task, "goal.pose", f"not a contact formation: {why}", list(g.goal_pose))

    depth = float(g.penetration(q))
    if depth > tol:
        fail(f"the part penetrates a fixture by {depth * 1e3:.3g} mm")
    rows = [int(i) for i in np.flatnonzero(g.active(q, tol=tol))]
    if not rows:
        fail(f"no contact within {tol * 1e3:g} mm")
    _, s = g.distances(q)
    if _degenerate(g, rows, s):
        fail("a vertex on a corner or on two edges at once (a vertex-vertex contact)")
    if not bool(g.in_region(q)):
        fail("outside the region")


def _place(g: TaskGeometry, prim, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` poses with primitive ``prim`` exactly in contact, shape (n, 4): the yaw drawn
    from the region's range, the contact point along the edge, δ over the stroke when the
    primitive moves with the compliant element."""
    theta = rng.uniform(g.region.yaw[0], g.region.yaw[1], n)
    s = rng.uniform(0.02, 0.98, n)
    delta = rng.uniform(0.0, g.cap_travel, n) if prim.involves_head else np.zeros(n)
    q = np.stack([np.zeros(n), np.zeros(n), theta, delta], -1)
    if prim.kind == "VE":
        edge = g.edges[prim.edge]
        target = edge.p0 + s[:, None] * (edge.p1 - edge.p0)
        vertex = g.spindle_vertices(q)[:, prim.vertex]  # at x = y = 0
        q[:, :2] = target - vertex
    else:
        p0, p1, _ = g.spindle_edges(q)
        point = p0[:, prim.edge] + s[:, None] * (p1[:, prim.edge] - p0[:, prim.edge])
        q[:, :2] = g.vertices[prim.vertex].p - point
    return q


def _features(g: TaskGeometry, key: Iterable[str]) -> frozenset[str]:
    """The fixture edges and corners that the primitives ``key`` touch."""
    out = set()
    for label in key:
        p = g.primitives[g.index[label]]
        out.add(g.edges[p.edge].label if p.kind == "VE" else g.vertices[p.vertex].letter)
    return frozenset(out)


def _goal_keys(
    g: TaskGeometry, found: dict[frozenset, list[np.ndarray]], tol: float
) -> tuple[frozenset, list[frozenset]]:
    """The goal pose's formation, and every formation of the goal state (see the module
    docstring) in ``found``'s order."""
    rows = Projector(g, tol).active_rows(np.array(g.goal_pose, dtype=float))
    at_goal = frozenset(g.primitives[r].label for r in rows)
    faces = _features(g, at_goal)
    keys = [
        k
        for k, w in found.items()
        if k == at_goal or (k and faces <= _features(g, k) and any(bool(g.at_goal(q)) for q in w))
    ]
    return at_goal, keys


def _label(primitives: Iterable[str]) -> str:
    return "+".join(sorted(primitives))


def _catalogue(
    g: TaskGeometry,
    found: dict[frozenset, list[np.ndarray]],
    adjacency: set[tuple[frozenset, frozenset]],
    tol: float,
) -> FormationCatalogue:
    goal_key, seated_keys = _goal_keys(g, found, tol)
    others = sorted(
        (k for k in found if k and k not in seated_keys), key=lambda k: (len(k), _label(k))
    )
    ids: dict[frozenset, str] = {frozenset(): NO_CONTACT_ID}
    for k in seated_keys:
        ids[k] = SEATED_ID
    for n, k in enumerate(others, start=3):
        ids[k] = str(n)
    formations: list[Formation] = []
    if seated_keys:
        best = goal_key
        q = next((q for q in found[best] if g.at_goal(q)), np.array(g.goal_pose, dtype=float))
        formations.append(
            Formation(
                id=SEATED_ID,
                primitives=tuple(sorted(best)),
                label="seated",
                dof=constraint_dof(g, q, sorted(best)),
                witness=tuple(float(v) for v in q),
                members=tuple(tuple(sorted(k)) for k in sorted(seated_keys, key=_label)),
            )
        )
    start_q = np.array(g.start_pose, dtype=float)
    formations.append(
        Formation(
            id=NO_CONTACT_ID,
            primitives=(),
            label="no contact",
            dof=g.task_dof,
            witness=tuple(float(v) for v in start_q),
            members=((),),
        )
    )
    for k in others:
        q = found[k][0]
        formations.append(
            Formation(
                id=ids[k],
                primitives=tuple(sorted(k)),
                label=_label(k),
                dof=constraint_dof(g, q, sorted(k)),
                witness=tuple(float(v) for v in q),
                members=(tuple(sorted(k)),),
            )
        )
    events: set[tuple[str, str]] = set()
    for a, b in adjacency:
        ia, ib = ids.get(a), ids.get(b)
        if ia is None or ib is None or ia == ib:
            continue
        events.add((ia, ib))
        events.add((ib, ia))
    ordered = sorted(events, key=lambda e: (int(e[0]), int(e[1])))
    formations.sort(key=lambda f: int(f.id))
    return FormationCatalogue(formations=tuple(formations), events=tuple(ordered), tol=tol)


def with_neighbour_events(catalogue: FormationCatalogue) -> FormationCatalogue:
    """The catalogue with an event between every two formations one primitive apart.

    Sampling finds most events as it passes from one formation to the next, but not all:
    a formation seen only where the sampling never crossed out of it has no events, and
    the planner has no way on from it. Every pair whose primitive sets (any member's)
    differ by one primitive, added or removed, is a neighbouring pair by definition: from
    the larger one, that contact can always be broken, and from the smaller one made.
    """
    sets = [
        (f.id, frozenset(m)) for f in catalogue.formations for m in f.members or (f.primitives,)
    ]
    events = set(catalogue.events)
    for a, sa in sets:
        for b, sb in sets:
            if a != b and len(sb) == len(sa) + 1 and sa < sb:
                events.add((a, b))
                events.add((b, a))
    ordered = tuple(sorted(events, key=lambda e: (int(e[0]), int(e[1]))))
    return FormationCatalogue(formations=catalogue.formations, events=ordered, tol=catalogue.tol)


def keep_ids(
    catalogue: FormationCatalogue, previous: FormationCatalogue, keep_events: bool = True
) -> FormationCatalogue:
    """Merge ``catalogue`` into ``previous``: what both have keeps the previous id.

    Formations of ``previous`` that this enumeration did not find are kept (the sampling
    finds a random subset of the rarer formations, so refinements accumulate); where both
    have a formation, this enumeration's description (members, witness) is taken. New
    formations take ids after the largest previous one, in the catalogue's order. Events:
    this enumeration's, plus the previous ones when ``keep_events``.
    """
    current = {f.label: f for f in catalogue.formations}
    by_label = {f.label: f for f in previous.formations}
    by_label.update(current)
    new_id = {f.label: f.id for f in previous.formations}
    next_id = max(int(f.id) for f in previous.formations) + 1
    for f in catalogue.formations:
        if f.label not in new_id:
            new_id[f.label] = str(next_id)
            next_id += 1
    formations = sorted(
        (dataclasses.replace(f, id=new_id[label]) for label, f in by_label.items()),
        key=lambda f: int(f.id),
    )
    label_of_new = {f.id: f.label for f in catalogue.formations}
    events = set(previous.events) if keep_events else set()
    events |= {(new_id[label_of_new[a]], new_id[label_of_new[b]]) for a, b in catalogue.events}
    return FormationCatalogue(
        formations=tuple(formations),
        events=tuple(sorted(events, key=lambda e: (int(e[0]), int(e[1])))),
        tol=catalogue.tol,
    )


def catalogue_to_json(catalogue: FormationCatalogue) -> dict:
    """A JSON-ready dict of the catalogue (see :func:`catalogue_from_json`)."""
    return {
        "tol": catalogue.tol,
        "formations": [
            {
                "id": f.id,
                "label": f.label,
                "dof": f.dof,
                "primitives": list(f.primitives),
                "witness": list(f.witness),
                "members": [list(m) for m in f.members],
            }
            for f in catalogue.formations
        ],
        "events": [list(e) for e in catalogue.events],
    }


def catalogue_from_json(data: dict) -> FormationCatalogue:
    """The catalogue saved by :func:`catalogue_to_json`."""
    formations = tuple(
        Formation(
            id=str(f["id"]),
            primitives=tuple(f["primitives"]),
            label=f["label"],
            dof=int(f["dof"]),
            witness=tuple(float(v) for v in f["witness"]),
            members=tuple(tuple(m) for m in f["members"]),
        )
        for f in data["formations"]
    )
    events = tuple((str(a), str(b)) for a, b in data["events"])
    return FormationCatalogue(formations=formations, events=events, tol=float(data["tol"]))


def spindle_data_dir():
    """The package directory holding the spindle task's shipped model files."""
    from hds_pbd.examples import data_dir

    return data_dir() / "spindle"


def load_spindle_catalogue() -> FormationCatalogue:
    """The shipped catalogue of the spindle task's formations (``data/spindle``)."""
    import json

    path = spindle_data_dir() / "formations.json"
    return catalogue_from_json(json.loads(path.read_text()))


def spindle_task_path() -> str:
    """Path of the shipped task YAML of the spindle task (the default ``--task``)."""
    return str(spindle_data_dir() / "task.yaml")
