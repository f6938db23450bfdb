"""Features of sensed samples for the learned monitor, scaled by the expected sensor noise.

:class:`FeatureMap` (per primitive, per load cell, the pose and the temporal context) and
:func:`context_reference` (what the context compares a sample with).
"""

from __future__ import annotations

import math

import numpy as np

from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.noise import NoiseModel


class FeatureMap:
    """Features of sensed samples, scaled by the expected sensor noise.

    Parameters
    ----------
    geometry
        The task geometry.
    noise
        Expected sensor noise; distances are measured in ``sigma_d`` (one position standard
        deviation at a primitive, as in the geometric monitor) and forces in ``sigma_f``.
    context
        Append the temporal context: the change of the pose and of the load cells' forces
        since the previous sample.

    Attributes
    ----------
    size
        Number of features per sample: ``2 n_prim + 8 n_cells + 4``, plus
        ``4 + n_forces`` with :attr:`context`.
    n_prim
        The task's contact primitives.
    n_cells, n_forces
        Its load cells and the sensed force components (``2 n_cells``: x, y of each in
        the order of :attr:`TaskGeometry.load_cells <hds_pbd.contact.geometry.TaskGeometry>`).
    """

    def __init__(
        self,
        geometry: TaskGeometry,
        noise: NoiseModel,
        context: bool = True,
    ) -> None:
        self.geometry = g = geometry
        self.noise = noise
        self.context = bool(context)
        sx, sy, sth, sde = noise.pose_std
        self.sigma_d = math.sqrt(sx**2 + sy**2 + (g.half_length * sth) ** 2 + sde**2) + 1e-4
        self.sigma_f = max(noise.force_std, 0.05)
        self.n_prim = n = len(g.primitives)
        self.n_cells = len(g.load_cells)
        self.n_forces = 2 * self.n_cells
        # The length the part's edges that its compliant element shortens have at δ = 0
        # (the spindle's sides; any length for a rigid part, whose features it only scales).
        self._shrinking = g._shrinking_length or 2.0 * g.half_length
        # Signed distance, and the contact point's distances from the two ends of its edge,
        # are all linear in the 24 pose features of :meth:`_pose_features` (the edges the
        # compliant element moves shrink with δ): one product gives them, in σ_d. The
        # coefficients are solved from the task geometry at a few poses and checked to be
        # exact.
        rng = np.random.default_rng(0)
        lo = np.array([-0.15, -0.12, -1.0, 0.0])
        hi = np.array([0.15, 0.06, 1.0, g.cap_travel])
        poses = rng.uniform(lo, hi, (64, 4))
        feats = np.array([self._pose_features(*q) for q in poses])
        shrinks, fixed_len = self._edge_lengths(g)
        targets = []
        for q in poses:
            ds, _ = g.distances_stacked(q)
            length = np.where(shrinks, self._shrinking - q[3], fixed_len)
            along = ds[1] * length
            targets.append(np.concatenate([ds[0], along, length - along]))
        target = np.array(targets) / self.sigma_d
        coef, *_ = np.linalg.lstsq(feats, target, rcond=None)
        if np.abs(feats @ coef - target).max() > 1e-6:
            raise AssertionError("FeatureMap: the distances are not linear in the pose features")
        self._coef = coef
        # Clipping: distances to [-4, 8], distances from the edge's ends to [-4, 4]
        # (the first and second n features).
        self._hi = np.concatenate([np.full(n, 8.0), np.full(n, 4.0)])
        self._lo = np.full(2 * n, -4.0)
        self._n2 = 2 * n
        self._inv_3sigma_f = 1.0 / (3.0 * self.sigma_f)
        self._inv_10sigma_f = 1.0 / (10.0 * self.sigma_f)
        self._pose_scale = (10.0, 10.0, 1.0, 1.0 / max(g.cap_travel, 1e-6))
        self._delta_scale = tuple(
            1.0 / (2.0 * v) if v > 0 else 1.0 for v in (sx, sy, max(sth, 1e-4), max(sde, 1e-5))
        )
        context_size = 4 + self.n_forces if self.context else 0
        self.size = 2 * n + 8 * self.n_cells + 4 + context_size

    @staticmethod
    def _edge_lengths(g: TaskGeometry) -> tuple[np.ndarray, np.ndarray]:
        """Per primitive: whether its edge is one the compliant element shortens (by δ),
        and its edge's length otherwise, m; shapes (n_primitives,) each.

        A fixture edge (VE) keeps its length; a part edge (EV) between a moved and an
        unmoved vertex, along the compliance direction, shortens by δ (the spindle's sides
        ``ab`` and ``cd``); the others keep their length (the spindle's faces: 2 × radius).
        """
        local = g._local_vertices
        head = g._head_mask
        direction = g._delta_direction
        n_v = len(local)
        shrinks, fixed = [], []
        for p in g.primitives:
            if p.kind == "VE":
                shrinks.append(False)
                fixed.append(g.edges[p.edge].length)
                continue
            e, nxt = p.edge, (p.edge + 1) % n_v
            sigma = local[nxt] - local[e]
            length = float(np.hypot(*sigma))
            rate = (head[nxt] - head[e]) * float((sigma / length) @ direction)
            shrinks.append(rate != 0.0)
            fixed.append(length)
        return np.array(shrinks), np.array(fixed)

    def transform(
        self,
        poses: np.ndarray,
        forces: np.ndarray,
        previous_poses: np.ndarray | None = None,
        previous_forces: np.ndarray | None = None,
    ) -> np.ndarray:
        """Features of sensed samples.

        Parameters
        ----------
        poses
            Sensed part poses (x m, y m, θ rad, δ m), shape (n, 4).
        forces
            Sensed load cell forces (x, y of each load cell in turn; the spindle's: left x,
            left y, right x, right y), N, shape (n, :attr:`n_forces`).
        previous_poses, previous_forces
            The sample before each one (shapes (n, 4) and (n, :attr:`n_forces`)), for the
            temporal context; ``None``:
            the sample itself (no change).

        Returns
        -------
        numpy.ndarray
            Shape (n, :attr:`size`), float32; row ``k`` is ``features_one`` of sample ``k``
            (one code path for training and use).
        """
        q = np.asarray(poses, dtype=float).reshape(-1, 4)
        f = np.asarray(forces, dtype=float).reshape(-1, self.n_forces)
        qp = q if previous_poses is None else np.asarray(previous_poses, dtype=float)
        fp = f if previous_forces is None else np.asarray(previous_forces, dtype=float)
        out = np.empty((q.shape[0], self.size), dtype=np.float32)
        for k in range(q.shape[0]):
            out[k] = self.features_one(q[k], f[k], qp[k], fp[k])
        return out

    def transform_one(self, pose: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Features of one sample with no change since the previous one, shape (1, size)."""
        return self.features_one(pose, forces)[None]

    def features_one(
        self,
        pose: np.ndarray,
        forces: np.ndarray,
        previous_pose: np.ndarray | None = None,
        previous_forces: np.ndarray | None = None,
    ) -> np.ndarray:
        """Features of one sample, shape (:attr:`size`,), float32 (the per-sample path).

        Layout: per primitive (each block of ``n_prim``) the signed distance in ``σ_d``
        clipped to [-4, 8], then the distance of the contact point from the edge's nearer
        end in ``σ_d`` clipped to [-4, 4]; then per load cell (the spindle's left, right)
        the force components in ``10 σ_f``, the same force in the part's frame (rotated by
        -θ), the
        unit force direction times its presence, the presence ``tanh(|F| / 3σ_f)`` and
        whether ``|F|`` exceeds three noise levels; then the pose (x, y in dm, θ rad,
        δ / cap travel); with :attr:`context`, the change of the pose (in two position
        standard deviations) and of the forces (in ``10 σ_f``) since ``previous_pose`` and
        ``previous_forces`` (none when they are ``None``).
        """
        x, y, th, de = pose.tolist() if isinstance(pose, np.ndarray) else map(float, pose)
        c, s = math.cos(th), math.sin(th)
        # The per-sample path keeps to few numpy calls on 1-d slices, with array operands
        # (a Python scalar operand, a 2-d row or a cast in a ufunc each cost more than the
        # arithmetic): ``r`` is the distances, then the two distances from the edge's ends.
        n, n2 = self.n_prim, self._n2
        r = np.array(self._pose_features(x, y, th, de, c, s)).dot(self._coef)
        ds, near = r[:n2], r[n:n2]
        # The second n: the contact point's distance from the nearer end of its edge.
        np.minimum(near, r[n2:], out=near)
        np.minimum(np.maximum(ds, self._lo, out=ds), self._hi, out=ds)
        out = np.empty(self.size, dtype=np.float32)
        out[:n2] = ds
        fv = forces.tolist() if isinstance(forces, np.ndarray) else [float(v) for v in forces]
        sig3, inv10 = self._inv_3sigma_f, self._inv_10sigma_f
        tail: list[float] = []
        for k in range(0, self.n_forces, 2):
            fx, fy = fv[k], fv[k + 1]
            mag = math.hypot(fx, fy)
            sat = math.tanh(mag * sig3)
            ratio = sat / max(mag, 1e-9)
            strong = min(max(mag * sig3 * 3.0 - 3.0, -3.0), 3.0) / 3.0
            tail += [
                fx * inv10,
                fy * inv10,
                (c * fx + s * fy) * inv10,
                (c * fy - s * fx) * inv10,
                fx * ratio,
                fy * ratio,
                sat,
                strong,
            ]
        px, py, pt, pd = self._pose_scale
        tail += [x * px, y * py, th * pt, de * pd]
        if self.context:
            if previous_pose is None or previous_forces is None:
                tail += [0.0] * (4 + self.n_forces)
            else:
                a, b, cc, d = self._delta_scale
                qx, qy, qt, qd = previous_pose
                tail += [(x - qx) * a, (y - qy) * b, (th - qt) * cc, (de - qd) * d]
                tail += [(v - w) * inv10 for v, w in zip(fv, previous_forces)]
        out[n2:] = tail
        return out

    def _pose_features(
        self,
        x: float,
        y: float,
        th: float,
        de: float,
        c: float | None = None,
        s: float | None = None,
    ) -> list[float]:
        """The 24 pose features the distances are linear in (see :meth:`features_one`).

        ``(c, s, x, y, 1, cδ, sδ, xc, yc, xs, ys, δ)`` with c = cos θ, s = sin θ, then the
        same divided by the length of the edges the compliant element shortens (the
        spindle's sides: 2 × half-length - δ).
        """
        if c is None or s is None:
            c, s = math.cos(th), math.sin(th)
        cd, sd, xc, yc, xs, ys = c * de, s * de, x * c, y * c, x * s, y * s
        inv = 1.0 / (self._shrinking - de)
        # One list, written out (the per-sample path builds it at every sample).
        return [
            c, s, x, y, 1.0, cd, sd, xc, yc, xs, ys, de,
            c * inv, s * inv, x * inv, y * inv, inv, cd * inv, sd * inv,
            xc * inv, yc * inv, xs * inv, ys * inv, de * inv,
        ]  # fmt: skip


def context_reference(values: np.ndarray, alpha: float = 1.0) -> np.ndarray:
    """What each sample of a series is compared with in the temporal context, shape (n, m).

    ``r_0 = v_0`` and ``r_k = (1 - alpha) r_(k-1) + alpha v_(k-1)``: with ``alpha = 1`` the
    previous sample (the default), with less an exponential average of the samples before,
    whose noise is ``sqrt(alpha / (2 - alpha))`` of one sample's.

    Parameters
    ----------
    values
        The series, shape (n, m).
    alpha
        Weight of the latest sample, in (0, 1].
    """
    v = np.asarray(values, dtype=float)
    if alpha == 1.0 or len(v) == 0:
        return np.concatenate([v[:1], v[:-1]])
    out = np.empty_like(v)
    r = v[0].copy()
    out[0] = r
    for k in range(1, len(v)):
        r = (1.0 - alpha) * r + alpha * v[k - 1]
        out[k] = r
    return out


def _check_alpha(alpha: float) -> float:
    alpha = float(alpha)
    if not (0.0 < alpha <= 1.0):
        raise ValueError(f"context_alpha must be in (0, 1], got {alpha!r}")
    return alpha
