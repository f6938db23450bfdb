"""The 2-D task geometry: the part and the fixtures in the task plane, built from a task model.

:class:`TaskGeometry` reads a task model (:mod:`hds_pbd.task_model`; by default the bundled
spindle task, ``models/spindle/task_model.yaml``): the part's convex outline in its own
frame, the vertices its compliant element moves by δ, and every fixture's outline, edges,
convex vertices and convex pieces. For the spindle task, top view, world x to the right, y
away from the robot, the spindle is a rectangle whose length shrinks with its
compression δ; its vertices are lettered::

    d ----------- c        back side (+y_S)          head = spindle's spring-loaded end
    |  head   tail |                                  cap, on the left at θ = 0
    a ----------- b        front side (-y_S)

(``a`` head-front, ``b`` tail-front, ``c`` tail-back, ``d`` head-back) and its edges are
named by their vertices: ``ab`` front side, ``bc`` tail face, ``cd`` back side, ``da`` head
face. Each support is an outline of eight edges, numbered from the front edge round the
rebate to the outer face, 1-8 on the left support and 9-16 on the right one:

====  ==========================================  ====  ====
kind  edge                                        left  right
====  ==========================================  ====  ====
      front edge (y = 0)                          1     9
      inner face of the lip                       2     10
      front wall of the rebate (back of the lip)  3     11
      rebate floor                                4     12
      back wall of the rebate                     5     13
      inner face behind the rebate                6     14
      back edge                                   7     15
      outer face                                  8     16
====  ==========================================  ====  ====

The convex support vertices are lettered in upper case: ``A`` front-inner corner, ``B`` lip
corner (inner face / rebate front wall), ``C`` rebate mouth corner (back wall / inner face),
``D`` back-inner corner, ``E`` back-outer corner, ``F`` front-outer corner on the left
support; ``G``-``L`` the same on the right. The rebate's two inner corners are concave and
take no vertex contact (in any task: only a fixture's convex vertices do).

Order. The part's vertices and edges in outline order (edge k from vertex k to k + 1);
the fixtures in file order, within each its edges and convex vertices by name in natural
order (digits compared as numbers: ``2`` before ``10``). Primitives: every part vertex on
every fixture edge, then every fixture vertex on every part edge.

A contact primitive is a part vertex on a fixture edge (``a-4``) or a fixture vertex on
a part edge (``B-ab``). Its signed distance is positive when apart, zero in contact,
negative when penetrating.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.task_model import AssemblyTask, bundled_task_model_path, load_task_model

SPINDLE_VERTICES = ("a", "b", "c", "d")
"""The spindle's vertex names (as ``models/spindle/task_model.yaml`` gives them)."""
SPINDLE_EDGES = ("ab", "bc", "cd", "da")
"""The spindle's edge names."""
HEAD_VERTICES = ("a", "d")
"""The spindle's vertices on its cap (moved by δ)."""


@cache
def spindle_task_model() -> AssemblyTask:
    """The bundled spindle task model (``models/spindle/task_model.yaml``), read once."""
    return load_task_model(bundled_task_model_path("spindle"))


def natural_key(name: str) -> tuple:
    """Sort key of a name in natural order: runs of digits compare as numbers."""
    return tuple(
        (0, int(t), "") if t.isdigit() else (1, 0, t) for t in re.findall(r"\d+|\D+", name)
    )


@dataclass(frozen=True)
class SupportEdge:
    """One fixture edge (a support edge in the spindle task).

    Attributes
    ----------
    label
        Its name in the task model (``"4"``): the part of a primitive's label after ``-``.
    side
        The fixture's name (the spindle's supports: ``"left"`` or ``"right"``).
    name
        What it is (``"rebate floor"``; the task model's description).
    p0, p1
        End points, m, shape (2,): the contact parameter runs from 0 at p0 to 1 at p1.
    normal
        Outward unit normal (from the support into free space), shape (2,).
    """

    label: str
    side: str
    name: str
    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray

    @property
    def number(self) -> int:
        """The edge's number, for a numbered edge (the spindle's supports: 1-16)."""
        return int(self.label)

    @property
    def length(self) -> float:
        """Edge length, m."""
        return float(np.linalg.norm(self.p1 - self.p0))


@dataclass(frozen=True)
class SupportVertex:
    """One convex fixture vertex: its name (a letter in the spindle task), the fixture,
    what it is, position, m, shape (2,)."""

    letter: str
    side: str
    name: str
    p: np.ndarray


@dataclass(frozen=True)
class Primitive:
    """A contact primitive.

    Attributes
    ----------
    label
        ``"a-4"`` (part vertex on fixture edge) or ``"B-ab"`` (fixture vertex on part
        edge).
    kind
        ``"VE"`` or ``"EV"``.
    vertex, edge
        Indices: VE: part vertex and fixture edge; EV: fixture vertex and part edge.
    side
        The fixture involved.
    involves_head
        Whether it touches what the part's compliant element moves (a moved vertex, or an
        edge between two moved vertices), so that δ can change.
    load_cell
        The load cell its contact force reaches: the fixture's name when the fixture stands
        on one, ``None`` when it does not (the contact is then sensed by pose alone).
    """

    label: str
    kind: str
    vertex: int
    edge: int
    side: str
    involves_head: bool = False
    load_cell: str | None = None


def _rot(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def _axes(normals: np.ndarray) -> np.ndarray:
    """The directions of ``normals`` (shape (n, 2)) without the antiparallel repeats."""
    kept: list[np.ndarray] = []
    for n in normals:
        if not any(abs(float(n @ k)) > 1.0 - 1e-12 for k in kept):
            kept.append(n)
    return np.array(kept)


class TaskGeometry:
    """Part and fixtures in the task plane, and the contact primitives between them.

    Parameters
    ----------
    task
        The task model (default: the bundled spindle task,
        :func:`spindle_task_model`).
    dims
        The plant's dimensions (default: :data:`hds_pbd.plant.dimensions.DIMENSIONS`), for
        what is still the spindle's own outside this class (the learned monitor's training
        set reads its start pose).

    Attributes
    ----------
    region
        Where the part may be in a contact formation (the task model's ``region``).
    task_dof
        The part's degrees of freedom in the task plane: 4 (x, y, θ, δ) with a compliant
        element, 3 without (δ stays 0).
    fixtures
        The fixtures' names, in file order.
    load_cells
        The names of the fixtures that stand on a load cell, in file order: the order of
        the sensed forces, ``(fx, fy)`` of each in turn, shape (2 len(load_cells),) (the
        spindle: ``("left", "right")``, forces ``fl_x, fl_y, fr_x, fr_y``; the peg in
        hole: ``("block",)``).
    primitive_cells
        Per primitive, the index of its load cell in ``load_cells``, or -1 for a fixture
        without one, int, shape (n_primitives,).
    """

    def __init__(self, task: AssemblyTask | None = None, dims: TaskDimensions = DIMENSIONS) -> None:
        if isinstance(task, TaskDimensions):
            raise TypeError("TaskGeometry(task): pass a task model (dims= for the plant's)")
        task = spindle_task_model() if task is None else task
        self.task = task
        self.dims = dims
        part = task.part
        self.part_vertices = tuple(v.name for v in part.vertices)
        self.part_edges = tuple(e.name for e in part.edges)
        moving = part.compliance.vertices if part.compliance else ()
        self.head_vertices = tuple(self.part_vertices[i] for i in moving)
        self.radius = part.half_width
        self.half_length = part.half_length
        self.cap_travel = part.stroke
        self.friction = task.friction
        self.goal_pose = task.goal.pose
        self.start_pose = task.start
        self.region = task.region
        self.task_dof = 4 if part.compliance else 3
        self.fixtures = tuple(f.name for f in task.fixtures)
        self.load_cells = tuple(f.name for f in task.fixtures if f.load_cell)
        n_v = len(part.vertices)
        self._local_vertices = np.array([v.xy for v in part.vertices], dtype=float)
        self._head_mask = np.array([i in moving for i in range(n_v)], dtype=float)
        direction = np.array(part.compliance.direction if part.compliance else (1.0, 0.0))
        self._delta_direction = direction
        self._delta_shift = self._head_mask[:, None] * direction
        edges: list[SupportEdge] = []
        vertices: list[SupportVertex] = []
        pieces: list[np.ndarray] = []
        for fixture in task.fixtures:
            pts = [np.array(v.xy, dtype=float) for v in fixture.vertices]
            n_f = len(pts)
            for e in sorted(fixture.edges, key=lambda e: natural_key(e.name)):
                p0, p1 = pts[e.start], pts[e.end]
                t = (p1 - p0) / np.linalg.norm(p1 - p0)
                # Outward: the right-hand normal of the counter-clockwise outline, so the
                # left-hand one of an edge that runs clockwise.
                if e.end == (e.start + 1) % n_f:
                    n = np.array([t[1], -t[0]])
                else:
                    n = np.array([-t[1], t[0]])
                edges.append(SupportEdge(e.name, fixture.name, e.description, p0, p1, n))
            corners = sorted(
                fixture.convex_vertices, key=lambda i: natural_key(fixture.vertices[i].name)
            )
            for i in corners:
                v = fixture.vertices[i]
                vertices.append(SupportVertex(v.name, fixture.name, v.description, pts[i]))
            pieces += [np.array(p.points, dtype=float) for p in fixture.pieces]
        self.edges = tuple(edges)
        self.vertices = tuple(vertices)
        self._pieces = pieces
        self._pieces_of = [f.name for f in task.fixtures for _ in f.pieces]
        self._piece_axes = [
            _axes(
                np.array(
                    [[b[1] - a[1], a[0] - b[0]] for a, b in zip(p, np.roll(p, -1, 0), strict=True)]
                )
            )
            for p in pieces
        ]
        self._piece_axes = [a / np.linalg.norm(a, axis=1, keepdims=True) for a in self._piece_axes]
        self._check_normals()
        head = set(self.head_vertices)
        cells = set(self.load_cells)
        prims: list[Primitive] = []
        for vi, v in enumerate(self.part_vertices):
            for ei, e in enumerate(self.edges):
                cell = e.side if e.side in cells else None
                label = f"{v}-{e.label}"
                prims.append(Primitive(label, "VE", vi, ei, e.side, v in head, cell))
        for wi, w in enumerate(self.vertices):
            for si, name in enumerate(self.part_edges):
                both = {self.part_vertices[si], self.part_vertices[(si + 1) % n_v]} <= head
                cell = w.side if w.side in cells else None
                prims.append(Primitive(f"{w.letter}-{name}", "EV", wi, si, w.side, both, cell))
        self.primitives = tuple(prims)
        self.primitive_cells = np.array(
            [-1 if p.load_cell is None else self.load_cells.index(p.load_cell) for p in prims],
            dtype=int,
        )
        self.index = {p.label: i for i, p in enumerate(prims)}
        self._ve = np.array([p.kind == "VE" for p in prims])
        self._edge_p0 = np.array([e.p0 for e in self.edges])
        self._edge_p1 = np.array([e.p1 for e in self.edges])
        self._edge_n = np.array([e.normal for e in self.edges])
        self._vert_p = np.array([w.p for w in self.vertices])
        self._edge_seg = self._edge_p1 - self._edge_p0
        self._edge_inv_len2 = 1.0 / (self._edge_seg**2).sum(-1)
        self._edge_n_p0 = (self._edge_n * self._edge_p0).sum(-1)
        self._edge_seg_p0 = (self._edge_seg * self._edge_p0).sum(-1)
        self._head = np.array([p.involves_head for p in prims])
        # distances_stacked: VE distances and positions from one batched product (by the
        # edge normals, then by the edge directions); EV from the part's edges in order.
        n_e = len(self.edges)
        self._ve_weights = np.ascontiguousarray(np.stack([self._edge_n.T, self._edge_seg.T]))
        self._ve_offset = np.stack([self._edge_n_p0, self._edge_seg_p0])[:, None, :]
        self._ve_scale = np.stack([np.ones(n_e), self._edge_inv_len2])[:, None, :]
        self._next_vertex = (np.arange(n_v) + 1) % n_v
        self._normal_sign = np.array([[1.0], [-1.0]])
        self._linear = self._linear_coefficients()
        self._part_axes = _axes(np.array(self._local_normals))

    def _linear_coefficients(self) -> np.ndarray:
        """The coefficients of :meth:`distances_linear`, shape (n_features, 2 n_primitives).

        Features ``(c, s, x, y, 1, cδ, sδ, xc, yc, xs, ys, δ)`` (c = cos θ, s = sin θ),
        then the same divided by the length of the edges that δ shortens.
        """
        c, s, x, y, one, cd, sd, xc, yc, xs, ys, de = range(12)
        n_feat = 24
        local = self._local_vertices  # at δ = 0
        head = self._head_mask
        dx, dy = (float(v) for v in self._delta_direction)
        n_v = len(local)
        coef = np.zeros((2, len(self.primitives), n_feat))
        n_e = len(self.edges)
        # VE (spindle vertex i on support edge e): w . v_i - w . p0_e for w the edge's normal
        # (distance) or direction over its squared length (position), with
        # v = (c lx - s ly + x, s lx + c ly + y) and lx growing with δ on the head.
        for i, (lx, ly) in enumerate(local):
            for e in range(n_e):
                for row, (wx, wy), w_p0, scale in (
                    (0, self._edge_n[e], self._edge_n_p0[e], 1.0),
                    (1, self._edge_seg[e], self._edge_seg_p0[e], self._edge_inv_len2[e]),
                ):
                    k = coef[row, i * n_e + e]
                    k[c], k[s] = wx * lx + wy * ly, wy * lx - wx * ly
                    k[cd] = (wx * dx + wy * dy) * head[i]
                    k[sd] = (wy * dx - wx * dy) * head[i]
                    k[x], k[y], k[one] = wx, wy, -w_p0
                    k *= scale
        # EV (support vertex p on spindle edge e, from vertex e to e + 1): the edge's
        # local unit normal m and direction u are fixed (δ only shortens it); with R the
        # rotation and t = (x, y): distance p . R m - l_e . m - t . R m, position
        # (p . R u - l_e . u - t . R u) / length.
        shrinking = None
        self._local_normals = []
        for e in range(n_v):
            nxt = (e + 1) % n_v
            sigma = local[nxt] - local[e]
            length = float(np.hypot(*sigma))
            u = sigma / length
            m = np.array([u[1], -u[0]])
            self._local_normals.append((float(m[0]), float(m[1])))
            rate = (head[nxt] - head[e]) * (u[0] * dx + u[1] * dy)  # d(length)/dδ
            if rate != 0.0:
                if abs(rate + 1.0) > 1e-12 or (shrinking is not None and shrinking != length):
                    raise AssertionError("distances_linear: the head edges must shrink alike")
                shrinking = length
            for w, (px, py) in enumerate(self._vert_p):
                col = n_v * n_e + n_v * w + e
                for row, vec in ((0, m), (1, u)):
                    k = np.zeros(12)
                    k[c], k[s] = px * vec[0] + py * vec[1], py * vec[0] - px * vec[1]
                    k[one], k[de] = -(local[e] @ vec), -head[e] * (vec[0] * dx + vec[1] * dy)
                    k[xc], k[yc], k[ys], k[xs] = -vec[0], -vec[1], -vec[0], vec[1]
                    if row == 0:
                        coef[0, col, :12] = k
                    elif rate == 0.0:
                        coef[1, col, :12] = k / length
                    else:
                        coef[1, col, 12:] = k
        self._shrinking_length = 0.0 if shrinking is None else shrinking
        return np.ascontiguousarray(coef.reshape(2 * len(self.primitives), n_feat).T)

    def _check_normals(self) -> None:
        for e in self.edges:
            probe = 0.5 * (e.p0 + e.p1) + 1e-4 * e.normal
            for piece, side in zip(self._pieces, self._pieces_of, strict=True):
                rel = probe - piece
                seg = np.roll(piece, -1, 0) - piece
                if side == e.side and np.all(seg[:, 0] * rel[:, 1] - seg[:, 1] * rel[:, 0] > 0):
                    raise AssertionError(f"edge {e.label}: normal does not point outward")

    # --- spindle -------------------------------------------------------------------------
    def spindle_vertices(self, q: np.ndarray) -> np.ndarray:
        """Spindle vertices a, b, c, d at poses ``q``.

        Parameters
        ----------
        q
            Poses (x m, y m, θ rad, δ m), shape (..., 4).

        Returns
        -------
        numpy.ndarray
            Shape (..., 4, 2), m.
        """
        q = np.asarray(q, dtype=float)
        local = self._local_vertices + q[..., 3, None, None] * self._delta_shift
        rot = _rot(q[..., 2])
        return np.einsum("...ij,...vj->...vi", rot, local) + q[..., None, :2]

    def spindle_edges(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Spindle edges ab, bc, cd, da: start points, end points, outward normals.

        Each of shape (..., 4, 2).
        """
        v = self.spindle_vertices(q)
        p0 = v
        p1 = np.roll(v, -1, axis=-2)
        t = p1 - p0
        t = t / np.linalg.norm(t, axis=-1, keepdims=True)
        n = np.stack([t[..., 1], -t[..., 0]], -1)  # a->b->c->d runs counter-clockwise
        return p0, p1, n

    # --- primitives ----------------------------------------------------------------------
    def distances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance and contact-point parameter of every primitive.

        Parameters
        ----------
        q
            Poses, shape (..., 4).

        Returns
        -------
        distance
            Signed distance along the edge's outward normal, m, shape (..., n_primitives).
        s
            Position of the contact point along the edge, 0 at its start and 1 at its
            end, shape (..., n_primitives).
        """
        q = np.asarray(q, dtype=float)
        v = self.spindle_vertices(q)  # (..., 4, 2)
        # VE: (..., 4 vertices, 16 edges)
        rel = v[..., :, None, :] - self._edge_p0  # (..., 4, 16, 2)
        seg = self._edge_p1 - self._edge_p0  # (16, 2)
        d_ve = np.einsum("...ved,ed->...ve", rel, self._edge_n)
        s_ve = np.einsum("...ved,ed->...ve", rel, seg) / np.einsum("ed,ed->e", seg, seg)
        # EV: (..., 12 support vertices, 4 spindle edges)
        p0, p1, n = self.spindle_edges(q)
        rel2 = self._vert_p[:, None, :] - p0[..., None, :, :]  # (..., 12, 4, 2)
        seg2 = p1 - p0  # (..., 4, 2)
        d_ev = np.einsum("...wed,...ed->...we", rel2, n)
        s_ev = (
            np.einsum("...wed,...ed->...we", rel2, seg2)
            / np.einsum("...ed,...ed->...e", seg2, seg2)[..., None, :]
        )
        lead = q.shape[:-1]
        d = np.concatenate([d_ve.reshape(*lead, -1), d_ev.reshape(*lead, -1)], -1)
        s = np.concatenate([s_ve.reshape(*lead, -1), s_ev.reshape(*lead, -1)], -1)
        return d, s

    def distances_one(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`distances` at one pose, fast (the monitor's per-sample path).

        Returns
        -------
        distance, s
            As :meth:`distances`, shape (n_primitives,).
        normals
            The spindle edges' outward normals ab, bc, cd, da, shape (4, 2).
        """
        ds, normals_t = self.distances_stacked(q)
        return ds[0], ds[1], np.ascontiguousarray(normals_t.T)

    def distances_stacked(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`distances_one` in two arrays (the same numbers, fewer steps).

        Returns
        -------
        ds
            Signed distance (row 0, m) and contact-point parameter (row 1) of every
            primitive, shape (2, n_primitives).
        normals_t
            The spindle edges' outward normals ab, bc, cd, da as columns, shape (2, 4).
        """
        x, y, th, de = float(q[0]), float(q[1]), float(q[2]), float(q[3])
        c, s_ = math.cos(th), math.sin(th)
        local = self._local_vertices + de * self._delta_shift
        v = local @ np.array([[c, s_], [-s_, c]])
        v += (x, y)
        # VE: linear in the vertex positions: v . n_e - p0_e . n_e (and likewise along e).
        ve = (v @ self._ve_weights - self._ve_offset) * self._ve_scale  # (2, 4, 16)
        vt = v.T
        ns = np.empty((2, 2, len(local)))  # part edges' normals and vectors, as columns
        seg = np.subtract(vt[:, self._next_vertex], vt, out=ns[1])
        sq = seg * seg
        length2 = sq[0] + sq[1]
        np.divide(seg[::-1] * self._normal_sign, np.sqrt(length2), out=ns[0])
        along = ns * vt  # (2, 2, 4): the dot products' terms
        ev = self._vert_p @ ns - (along[:, 0] + along[:, 1])[:, None, :]  # (2, 12, 4)
        ev[1] /= length2
        lead = (2, -1)
        return np.concatenate([ve.reshape(lead), ev.reshape(lead)], axis=1), ns[0]

    def distances_linear(self, q: Sequence[float]) -> tuple[np.ndarray, list[float]]:
        """:meth:`distances_stacked` from one product: the same up to rounding (~1e-15 m).

        Every distance and contact-point parameter is linear in a few features of the pose
        (cos θ and sin θ, their products with x, y and δ, and these over the length of the
        edges δ shortens), so one matrix product gives them all.

        Parameters
        ----------
        q
            One pose (x m, y m, θ rad, δ m).

        Returns
        -------
        ds
            Signed distance (row 0, m) and contact-point parameter (row 1) of every
            primitive, shape (2, n_primitives).
        normal_angles
            Directions of the spindle edges' outward normals ab, bc, cd, da, rad.
        """
        # The features of distance_features, each coordinate read once (in the order that
        # decides which bad coordinate raises first).
        de = float(q[3])
        th = float(q[2])
        c, s = math.cos(th), math.sin(th)
        x, y = float(q[0]), float(q[1])
        cd, sd, xc, yc, xs, ys = c * de, s * de, x * c, y * c, x * s, y * s
        shrinking = self._shrinking_length
        inv = 1.0 / (shrinking - de) if shrinking else 0.0
        f = (c, s, x, y, 1.0, cd, sd, xc, yc, xs, ys, de)
        f_inv = (c * inv, s * inv, x * inv, y * inv, 1.0 * inv, cd * inv, sd * inv)
        f_inv += (xc * inv, yc * inv, xs * inv, ys * inv, de * inv)
        ds = np.array(f + f_inv).dot(self._linear).reshape(2, -1)
        atan2 = math.atan2
        return ds, [atan2(s * mx + c * my, c * mx - s * my) for mx, my in self._local_normals]

    @property
    def distance_coefficients(self) -> np.ndarray:
        """The signed distances of :meth:`distances_linear` as a linear map of the first 12
        pose features ``(c, s, x, y, 1, cδ, sδ, xc, yc, xs, ys, δ)``, shape (12, n_primitives).
        """
        return self._linear[:12, : len(self.primitives)]

    @staticmethod
    def distance_features(q: Sequence[float]) -> list[float]:
        """The 12 pose features of :attr:`distance_coefficients` at pose ``q``:
        ``(c, s, x, y, 1, cδ, sδ, xc, yc, xs, ys, δ)`` with c = cos θ, s = sin θ."""
        x, y, th, de = float(q[0]), float(q[1]), float(q[2]), float(q[3])
        c, s = math.cos(th), math.sin(th)
        return [c, s, x, y, 1.0, c * de, s * de, x * c, y * c, x * s, y * s, de]

    @staticmethod
    def feature_jacobian(q: Sequence[float]) -> np.ndarray:
        """d(feature)/dq of the 12 features of :attr:`distance_coefficients`, shape (4, 12).

        ``feature_jacobian(q) @ distance_coefficients`` is the Jacobian of every
        primitive's signed distance with respect to (x m, y m, θ rad, δ m), transposed:
        shape (4, n_primitives), m per unit of each pose coordinate.
        """
        x, y, th, de = float(q[0]), float(q[1]), float(q[2]), float(q[3])
        c, s = math.cos(th), math.sin(th)
        return np.array(
            [
                [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, c, 0.0, s, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, c, 0.0, s, 0.0],
                [-s, c, 0.0, 0.0, 0.0, -s * de, c * de, -x * s, -y * s, x * c, y * c, 0.0],
                [0.0, 0.0, 0.0, 0.0, 0.0, c, s, 0.0, 0.0, 0.0, 0.0, 1.0],
            ]
        )

    def active(self, q: np.ndarray, tol: float = 5e-4, s_margin: float = 0.0) -> np.ndarray:
        """Which primitives are in contact: ``|distance| <= tol`` with the point on the edge.

        Returns a boolean array, shape (..., n_primitives).
        """
        d, s = self.distances(q)
        return (np.abs(d) <= tol) & (s >= -s_margin) & (s <= 1.0 + s_margin)

    def jacobian(
        self, q: np.ndarray, rows: np.ndarray | None = None, step: float = 1e-7
    ) -> np.ndarray:
        """d(distance)/dq of primitives ``rows`` at one pose, shape (len(rows), 4)."""
        q = np.asarray(q, dtype=float).reshape(4)
        qs = np.concatenate([q + step * np.eye(4), q - step * np.eye(4)])
        d, _ = self.distances(qs)
        if rows is not None:
            d = d[:, rows]
        return ((d[:4] - d[4:]) / (2 * step)).T

    def penetration(self, q: np.ndarray) -> np.ndarray:
        """Deepest overlap of the part with any fixture piece, m, shape (...,).

        Separating-axis overlap of the (convex) part with each convex piece of each
        fixture; 0 when apart.
        """
        q = np.asarray(q, dtype=float)
        v = self.spindle_vertices(q)  # (..., n_v, 2)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        mx, my = self._part_axes[:, 0], self._part_axes[:, 1]
        # The part's edge normals, turned by θ: (..., n_axes, 2).
        part_axes = np.stack(
            [c[..., None] * mx - s[..., None] * my, s[..., None] * mx + c[..., None] * my], -1
        )
        pv_part = np.einsum("...vd,...ad->...av", v, part_axes)
        deepest = np.zeros(q.shape[:-1])
        for corners, axes in zip(self._pieces, self._piece_axes, strict=True):
            pv = np.einsum("...vd,ad->...av", v, axes)
            pb = corners @ axes.T  # (n_corners, n_axes)
            o1 = np.minimum(pv.max(-1) - pb.min(0), pb.max(0) - pv.min(-1))
            pb2 = np.einsum("cd,...ad->...ac", corners, part_axes)
            o2 = np.minimum(pv_part.max(-1) - pb2.min(-1), pb2.max(-1) - pv_part.min(-1))
            overlap = np.minimum(o1.min(-1), o2.min(-1))
            deepest = np.maximum(deepest, np.maximum(overlap, 0.0))
        return deepest

    def contact_point(self, q: np.ndarray, label: str) -> np.ndarray:
        """Where primitive ``label`` touches, m, shape (2,), at one pose."""
        p = self.primitives[self.index[label]]
        if p.kind == "VE":
            return self.spindle_vertices(q)[p.vertex]
        return self.vertices[p.vertex].p

    def force_directions(self, q: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray]:
        """The force a compressive contact puts on the support: normal and tangent, shape (2,).

        The force on the support lies in the friction cone ``normal ± µ tangent``.
        """
        p = self.primitives[self.index[label]]
        if p.kind == "VE":
            n = -self.edges[p.edge].normal  # the spindle vertex pushes into the support
        else:
            _, _, normals = self.spindle_edges(q)
            n = normals[p.edge]  # the spindle edge pushes the support vertex outward
        return n, np.array([-n[1], n[0]])

    def at_goal(self, q: np.ndarray, slack: float = 1e-9) -> np.ndarray:
        """Whether poses ``q`` are within the goal's tolerance of the goal pose.

        Within the tolerance: the part frame's origin no farther than
        ``goal.tolerance.position`` from the goal's (Euclidean, in the task plane), the yaw
        within ``goal.tolerance.angle`` and δ within ``goal.tolerance.compression`` (δ is 0
        for a rigid part), each bound widened by ``slack`` for rounding.

        Parameters
        ----------
        q
            Poses (x m, y m, θ rad, δ m), shape (..., 4).
        slack
            Added to every bound, in its unit (m or rad).

        Returns
        -------
        numpy.ndarray
            Boolean, shape (...,).
        """
        q = np.asarray(q, dtype=float)
        goal = self.task.goal
        gx, gy, gth, gde = goal.pose
        near = np.hypot(q[..., 0] - gx, q[..., 1] - gy) <= goal.position_tolerance + slack
        turned = np.abs(q[..., 2] - gth) <= goal.angle_tolerance + slack
        compression = goal.compression_tolerance or 0.0
        pressed = np.abs(q[..., 3] - gde) <= compression + slack
        return near & turned & pressed

    def seated(self, q: np.ndarray) -> np.ndarray:
        """:meth:`at_goal` (the spindle's name for it: both ends seated in their rebates)."""
        return self.at_goal(q)

    def in_region(self, q: np.ndarray) -> np.ndarray:
        """Whether poses ``q`` (shape (..., 4)) lie in the task region, shape (...,).

        The part frame's origin within ``region.x`` × ``region.y`` and the yaw within
        ``region.yaw``, bounds included.
        """
        q = np.asarray(q, dtype=float)
        (x0, x1), (y0, y1), (t0, t1) = self.region.x, self.region.y, self.region.yaw
        x, y, th = q[..., 0], q[..., 1], q[..., 2]
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1) & (th >= t0) & (th <= t1)

    def signed_distance_to_goal(self) -> float:
        """δ at the goal pose, m."""
        return float(self.goal_pose[3])


def constraint_dof(
    geometry: TaskGeometry,
    q: np.ndarray,
    labels: list[str] | tuple[str, ...],
    task_dof: int | None = None,
    tol: float = 1e-6,
) -> int:
    """dof of a contact formation: task dof minus the rank of its constraint Jacobian.

    Parameters
    ----------
    q
        A pose in the formation, shape (4,).
    labels
        The formation's primitives.
    task_dof
        The task's dof (default: the geometry's, :attr:`TaskGeometry.task_dof`).
    """
    if task_dof is None:
        task_dof = geometry.task_dof
    if not labels:
        return task_dof
    rows = np.array([geometry.index[label] for label in labels])
    jac = geometry.jacobian(q, rows)
    return task_dof - int(np.linalg.matrix_rank(jac, tol=tol * max(1.0, np.abs(jac).max())))


def pose_text(q: np.ndarray) -> str:
    """``x=.. mm, y=.. mm, θ=..°, δ=.. mm``."""
    x, y, th, de = (float(v) for v in np.asarray(q).reshape(4))
    return f"x={x * 1e3:.1f} mm, y={y * 1e3:.1f} mm, θ={math.degrees(th):.1f}°, δ={de * 1e3:.1f} mm"
