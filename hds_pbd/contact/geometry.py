"""The 2-D task geometry of the spindle task, from the plant's single source of dimensions.

Top view, world x to the right, y away from the robot. The spindle is a rectangle whose
length shrinks with its compression δ; its vertices are lettered::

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
take no vertex contact.

A contact primitive is a spindle vertex on a support edge (``a-4``) or a support vertex on
a spindle edge (``B-ab``). Its signed distance is positive when apart, zero in contact,
negative when penetrating.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions

SPINDLE_VERTICES = ("a", "b", "c", "d")
SPINDLE_EDGES = ("ab", "bc", "cd", "da")
HEAD_VERTICES = ("a", "d")

EDGE_NAMES = (
    "front edge",
    "inner face of the lip",
    "front wall of the rebate",
    "rebate floor",
    "back wall of the rebate",
    "inner face behind the rebate",
    "back edge",
    "outer face",
)
VERTEX_NAMES = (
    "front-inner corner",
    "lip corner",
    "rebate mouth corner",
    "back-inner corner",
    "back-outer corner",
    "front-outer corner",
)


@dataclass(frozen=True)
class SupportEdge:
    """One numbered support edge.

    Attributes
    ----------
    number
        1-8 left, 9-16 right.
    side
        ``"left"`` or ``"right"``.
    name
        What it is (``"rebate floor"``).
    p0, p1
        End points, m, shape (2,).
    normal
        Outward unit normal (from the support into free space), shape (2,).
    """

    number: int
    side: str
    name: str
    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray

    @property
    def length(self) -> float:
        """Edge length, m."""
        return float(np.linalg.norm(self.p1 - self.p0))


@dataclass(frozen=True)
class SupportVertex:
    """One lettered (convex) support vertex: position, m, shape (2,)."""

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
        ``"a-4"`` (spindle vertex on support edge) or ``"B-ab"`` (support vertex on
        spindle edge).
    kind
        ``"VE"`` or ``"EV"``.
    vertex, edge
        Indices: VE: spindle vertex 0-3 and support edge 0-15; EV: support vertex 0-11 and
        spindle edge 0-3.
    side
        The support involved.
    """

    label: str
    kind: str
    vertex: int
    edge: int
    side: str

    @property
    def involves_head(self) -> bool:
        """Whether the primitive touches the spindle's head (so δ can change)."""
        if self.kind == "VE":
            return SPINDLE_VERTICES[self.vertex] in HEAD_VERTICES
        return SPINDLE_EDGES[self.edge] == "da"


def _rot(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


class TaskGeometry:
    """Spindle and supports in the task plane, and the contact primitives between them.

    Parameters
    ----------
    dims
        The task's dimensions (default: :data:`hds_pbd.plant.dimensions.DIMENSIONS`).
    """

    def __init__(self, dims: TaskDimensions = DIMENSIONS) -> None:
        self.dims = dims
        sp, su = dims.spindle, dims.supports
        self.radius = sp.radius
        self.half_length = sp.half_length
        self.cap_travel = sp.cap_travel
        self.friction = min(sp.friction, su.friction)
        edges: list[SupportEdge] = []
        vertices: list[SupportVertex] = []
        for k, side in enumerate(("left", "right")):
            s = su.sign(side)
            inner, floor = 0.5 * su.gap, 0.5 * su.gap + su.rebate_depth
            outer = 0.5 * su.gap + su.thickness
            y1, y2, y3 = su.lip, su.lip + su.rebate_width, su.depth
            # Outline in the order of the edge numbers, as |x| (mirrored for the left side).
            pts = [
                (outer, 0.0),
                (inner, 0.0),
                (inner, y1),
                (floor, y1),
                (floor, y2),
                (inner, y2),
                (inner, y3),
                (outer, y3),
            ]
            pts_w = [np.array([s * px, py]) for px, py in pts]
            for i in range(8):
                p0, p1 = pts_w[i], pts_w[(i + 1) % 8]
                t = (p1 - p0) / np.linalg.norm(p1 - p0)
                # The |x| traversal runs clockwise round the right support (solid on its
                # right): the outward normal is the left-hand one; mirrored, the other one.
                n = np.array([-t[1], t[0]])
                if s < 0:
                    n = -n
                edges.append(
                    SupportEdge(
                        number=8 * k + i + 1, side=side, name=EDGE_NAMES[i], p0=p0, p1=p1, normal=n
                    )
                )
            corner_pts = [
                (inner, 0.0),
                (inner, y1),
                (inner, y2),
                (inner, y3),
                (outer, y3),
                (outer, 0.0),
            ]
            for i, (px, py) in enumerate(corner_pts):
                vertices.append(
                    SupportVertex(
                        letter="ABCDEFGHIJKL"[6 * k + i],
                        side=side,
                        name=VERTEX_NAMES[i],
                        p=np.array([s * px, py]),
                    )
                )
        self.edges = tuple(edges)
        self.vertices = tuple(vertices)
        self._check_normals()
        prims: list[Primitive] = []
        for vi, v in enumerate(SPINDLE_VERTICES):
            for ei, e in enumerate(self.edges):
                prims.append(Primitive(f"{v}-{e.number}", "VE", vi, ei, e.side))
        for wi, w in enumerate(self.vertices):
            for si, name in enumerate(SPINDLE_EDGES):
                prims.append(Primitive(f"{w.letter}-{name}", "EV", wi, si, w.side))
        self.primitives = tuple(prims)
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
        r = self.radius
        self._local_vertices = np.array(
            [
                [-self.half_length, -r],
                [self.half_length, -r],
                [self.half_length, r],
                [-self.half_length, r],
            ]
        )
        self._boxes = [b for side in ("left", "right") for b in su.boxes(side).values()]
        self._side_right = np.array([p.side == "right" for p in prims])
        self._head = np.array([p.involves_head for p in prims])
        # distances_stacked: VE distances and positions from one batched product (by the
        # edge normals, then by the edge directions); EV from spindle edges ab, bc, cd, da.
        n_e = len(self.edges)
        self._ve_weights = np.ascontiguousarray(np.stack([self._edge_n.T, self._edge_seg.T]))
        self._ve_offset = np.stack([self._edge_n_p0, self._edge_seg_p0])[:, None, :]
        self._ve_scale = np.stack([np.ones(n_e), self._edge_inv_len2])[:, None, :]
        self._next_vertex = np.array([1, 2, 3, 0])
        self._normal_sign = np.array([[1.0], [-1.0]])
        self._linear = self._linear_coefficients()

    def _linear_coefficients(self) -> np.ndarray:
        """The coefficients of :meth:`distances_linear`, shape (n_features, 2 n_primitives).

        Features ``(c, s, x, y, 1, cδ, sδ, xc, yc, xs, ys, δ)`` (c = cos θ, s = sin θ),
        then the same divided by the length of the edges that δ shortens.
        """
        c, s, x, y, one, cd, sd, xc, yc, xs, ys, de = range(12)
        n_feat = 24
        local = self._local_vertices  # at δ = 0
        head = np.array([v in HEAD_VERTICES for v in SPINDLE_VERTICES], dtype=float)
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
                    k[cd], k[sd] = wx * head[i], wy * head[i]
                    k[x], k[y], k[one] = wx, wy, -w_p0
                    k *= scale
        # EV (support vertex p on spindle edge e, from vertex e to e + 1): the edge's
        # local unit normal m and direction u are fixed (δ only shortens it); with R the
        # rotation and t = (x, y): distance p . R m - l_e . m - t . R m, position
        # (p . R u - l_e . u - t . R u) / length.
        shrinking = None
        self._local_normals = []
        for e in range(4):
            nxt = (e + 1) % 4
            sigma = local[nxt] - local[e]
            length = float(np.hypot(*sigma))
            u = sigma / length
            m = np.array([u[1], -u[0]])
            self._local_normals.append((float(m[0]), float(m[1])))
            rate = (head[nxt] - head[e]) * u[0]  # d(length)/dδ
            if rate != 0.0:
                if abs(rate + 1.0) > 1e-12 or (shrinking is not None and shrinking != length):
                    raise AssertionError("distances_linear: the head edges must shrink alike")
                shrinking = length
            for w, (px, py) in enumerate(self._vert_p):
                col = 4 * n_e + 4 * w + e
                for row, vec in ((0, m), (1, u)):
                    k = np.zeros(12)
                    k[c], k[s] = px * vec[0] + py * vec[1], py * vec[0] - px * vec[1]
                    k[one], k[de] = -(local[e] @ vec), -head[e] * vec[0]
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
        su = self.dims.supports
        for e in self.edges:
            mid = 0.5 * (e.p0 + e.p1)
            probe = mid + 1e-4 * e.normal
            box = su.footprint(e.side)
            inside_solid = any(
                b.x_min < probe[0] < b.x_max and b.y_min < probe[1] < b.y_max
                for b in su.boxes(e.side).values()
            )
            if inside_solid or not np.isfinite(box.x_min):
                raise AssertionError(f"edge {e.number}: normal does not point outward")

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
        x_head = -self.half_length + q[..., 3]
        x_tail = np.full_like(x_head, self.half_length)
        r = self.radius
        local = np.stack(
            [
                np.stack([x_head, np.full_like(x_head, -r)], -1),
                np.stack([x_tail, np.full_like(x_head, -r)], -1),
                np.stack([x_tail, np.full_like(x_head, r)], -1),
                np.stack([x_head, np.full_like(x_head, r)], -1),
            ],
            -2,
        )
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
        local = self._local_vertices.copy()
        local[0, 0] += de
        local[3, 0] += de
        v = local @ np.array([[c, s_], [-s_, c]])
        v += (x, y)
        # VE: linear in the vertex positions: v . n_e - p0_e . n_e (and likewise along e).
        ve = (v @ self._ve_weights - self._ve_offset) * self._ve_scale  # (2, 4, 16)
        vt = v.T
        ns = np.empty((2, 2, 4))  # spindle edges' normals and vectors, as columns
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
        """Deepest overlap of the spindle with any support block, m, shape (...,).

        Separating-axis overlap of the spindle rectangle with each solid block of each
        support; 0 when apart.
        """
        q = np.asarray(q, dtype=float)
        v = self.spindle_vertices(q)  # (..., 4, 2)
        c, s = np.cos(q[..., 2]), np.sin(q[..., 2])
        axis_s = np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)  # (..., 2, 2)
        deepest = np.zeros(q.shape[:-1])
        for box in self._boxes:
            corners = box.corners()  # (4, 2)
            overlap = np.full(q.shape[:-1], np.inf)
            axes = [
                np.broadcast_to(np.array([1.0, 0.0]), v.shape[:-2] + (2,)),
                np.broadcast_to(np.array([0.0, 1.0]), v.shape[:-2] + (2,)),
                axis_s[..., 0, :],
                axis_s[..., 1, :],
            ]
            for ax in axes:
                pv = np.einsum("...vd,...d->...v", v, ax)
                pb = np.einsum("cd,...d->...c", corners, ax)
                o = np.minimum(pv.max(-1) - pb.min(-1), pb.max(-1) - pv.min(-1))
                overlap = np.minimum(overlap, o)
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

    def seated(self, q: np.ndarray, margin: float = 1e-3) -> np.ndarray:
        """Whether both spindle ends are inside their rebates, shape (...,)."""
        su = self.dims.supports
        v = self.spindle_vertices(q)
        inner = 0.5 * su.gap
        y_lo, y_hi = su.lip, su.lip + su.rebate_width
        head = v[..., [0, 3], :]
        tail = v[..., [1, 2], :]
        in_y = ((v[..., 1] >= y_lo - 1e-9) & (v[..., 1] <= y_hi + 1e-9)).all(-1)
        head_in = (head[..., 0] <= -inner - margin).all(-1)
        tail_in = (tail[..., 0] >= inner + margin).all(-1)
        return in_y & head_in & tail_in

    def signed_distance_to_goal(self) -> float:
        """δ when seated, m (the rebate floors 2 × depth apart plus the gap)."""
        return float(self.dims.seated_compression)


def constraint_dof(
    geometry: TaskGeometry,
    q: np.ndarray,
    labels: list[str] | tuple[str, ...],
    task_dof: int = 4,
    tol: float = 1e-6,
) -> int:
    """dof of a contact formation: task dof minus the rank of its constraint Jacobian.

    Parameters
    ----------
    q
        A pose in the formation, shape (4,).
    labels
        The formation's primitives.
    """
    if not labels:
        return task_dof
    rows = np.array([geometry.index[label] for label in labels])
    jac = geometry.jacobian(q, rows)
    return task_dof - int(np.linalg.matrix_rank(jac, tol=tol * max(1.0, np.abs(jac).max())))


def pose_text(q: np.ndarray) -> str:
    """``x=.. mm, y=.. mm, θ=..°, δ=.. mm``."""
    x, y, th, de = (float(v) for v in np.asarray(q).reshape(4))
    return f"x={x * 1e3:.1f} mm, y={y * 1e3:.1f} mm, θ={math.degrees(th):.1f}°, δ={de * 1e3:.1f} mm"
