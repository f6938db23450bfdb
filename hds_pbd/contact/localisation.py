"""Where the supports are, from the contacts the Process Monitor recognises.

A real cell never has its supports exactly where the model (and the demonstrations) put
them relative to the pose sensor: the execution's perturbations displace them by up to
2 mm. Every recognised contact says where they are. While the spindle is in formation F,
each of F's primitives p has (nearly) zero gap at the true pose, relative to the supports,
``q = q_s - (Δx, Δy, 0, 0)``, where ``q_s`` is the sensed pose and Δ the supports' offset.
Linearised about the sensed pose,

    d_p(q_s) = H_p Δ + n_p,    H_p = ∂d_p/∂(x, y) (q_s),

with ``n_p`` the gap's sensor noise, whose covariance follows from the pose noise through
the full Jacobian (at the tail, 0.5° of yaw noise is 0.9 mm of gap). A Kalman filter over
Δ takes these measurements at the sensor rate:

- prior Δ ~ N(0, σ0² I) (σ0 = 1.15 mm: the standard deviation of a uniform ±2 mm);
- a small random walk (``drift_std`` per √s), so that the estimate stays open to later
  contacts instead of freezing on the first;
- a primitive counts only while its support is loaded (sensed force above ``loaded_n``),
  so a contact the monitor still reports while it opens gives nothing;
- a measurement whose innovation is improbable (χ² above the 99.9 % point for its
  dimension) is left out: a misread formation says nothing about where the supports are;
- the estimate is kept within ``max_offset_m`` of the model.

A loaded contact does not have zero gap: the compliant spindle sinks in, a vertex more
than a face held flush (in the bundled demonstrations, -0.6 mm for the head's corner on
the rebate's wall, 0.0 mm with the head flush against it). So the gap a contact is
expected to have is the one the demonstrations showed in the same formation
(:func:`demonstrated_gaps`), else ``default_gap_m``; and the gaps of consecutive samples,
which share that error, count together as one measurement per ``correlated_samples``.

Plain Python and NumPy; the Drake wrapper is :class:`hds_pbd.systems.SupportLocaliser`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hds_pbd.contact.formations import FormationCatalogue, load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry

# χ² 99.9 % points for 1-8 degrees of freedom.
_CHI2_999 = (10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12)

PRIOR_STD_M = 0.002 / math.sqrt(3.0)
"""Prior standard deviation of each offset component, m: a uniform ±2 mm's."""


@dataclass(frozen=True)
class OffsetEstimate:
    """The supports' offset relative to the sensor frame, with its uncertainty.

    Attributes
    ----------
    offset
        (Δx, Δy), m, shape (2,): the supports are at their model position plus this, as
        the pose sensor sees them.
    covariance
        Its covariance, m², shape (2, 2).
    used
        How many sensor samples contributed a measurement.
    """

    offset: np.ndarray
    covariance: np.ndarray
    used: int = 0

    @property
    def std(self) -> np.ndarray:
        """Standard deviation of each component, m, shape (2,)."""
        return np.sqrt(np.diag(self.covariance))

    def to_vector(self) -> np.ndarray:
        """(Δx, Δy, Pxx, Pxy, Pyy, used), shape (6,): the Drake system's discrete state."""
        p = self.covariance
        return np.array([*self.offset, p[0, 0], p[0, 1], p[1, 1], float(self.used)])

    @classmethod
    def from_vector(cls, v: Sequence[float]) -> OffsetEstimate:
        """The inverse of :meth:`to_vector`."""
        v = np.asarray(v, float)
        return cls(
            offset=v[:2].copy(),
            covariance=np.array([[v[2], v[3]], [v[3], v[4]]]),
            used=int(v[5]),
        )


class SupportOffsetEstimator:
    """A Kalman filter of the supports' offset from recognised contacts.

    Parameters
    ----------
    catalogue
        The formations (for their primitives); default the shipped spindle catalogue.
    geometry
        The model geometry the offset is relative to.
    pose_std
        Sensor noise of (x m, y m, θ rad, δ m), shape (4,).
    prior_std
        Prior standard deviation of each offset component, m.
    drift_std
        Random-walk standard deviation of the offset per √s, m/√s.
    model_std
        Gap error the linear model does not explain (penetration of the soft contacts,
        linearisation), added to each measurement's noise, m.
    loaded_n
        A primitive is measured only while the sensed force on its support exceeds this, N.
    expected_gaps
        Gap expected at a loaded contact, by (formation id, primitive label), m (see
        :func:`demonstrated_gaps`).
    default_gap_m
        Expected gap of a contact not in ``expected_gaps``, m.
    correlated_samples
        Consecutive samples whose errors are taken as one measurement's (each sample's
        noise covariance is multiplied by this), >= 1.
    max_offset_m
        Bound on each offset component, m.
    """

    def __init__(
        self,
        catalogue: FormationCatalogue | None = None,
        geometry: TaskGeometry | None = None,
        *,
        pose_std: Sequence[float] = (0.0005, 0.0005, 0.008727, 0.0002),
        prior_std: float = PRIOR_STD_M,
        drift_std: float = 0.0002,
        model_std: float = 0.0002,
        loaded_n: float = 0.8,
        expected_gaps: Mapping[tuple[str, str], float] | None = None,
        default_gap_m: float = -0.0004,
        correlated_samples: float = 20.0,
        max_offset_m: float = 0.004,
    ) -> None:
        self.catalogue = catalogue or load_spindle_catalogue()
        self.geometry = geometry or TaskGeometry()
        pose_std = np.asarray(pose_std, float)
        if pose_std.shape != (4,) or not np.all(np.isfinite(pose_std)) or np.any(pose_std < 0):
            raise ValueError(f"pose_std must be 4 finite numbers >= 0, got {pose_std.tolist()}")
        for name, value in (
            ("prior_std", prior_std),
            ("drift_std", drift_std),
            ("model_std", model_std),
            ("loaded_n", loaded_n),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if not prior_std > 0:
            raise ValueError(f"prior_std must be > 0, got {prior_std!r}")
        if not (math.isfinite(default_gap_m) and math.isfinite(max_offset_m) and max_offset_m > 0):
            raise ValueError(
                "default_gap_m must be finite and max_offset_m > 0, got "
                f"{default_gap_m!r} and {max_offset_m!r}"
            )
        if not (math.isfinite(correlated_samples) and correlated_samples >= 1):
            raise ValueError(f"correlated_samples must be >= 1, got {correlated_samples!r}")
        self.correlated_samples = float(correlated_samples)
        self.max_offset = float(max_offset_m)
        gaps = dict(expected_gaps or {})
        self.pose_var = pose_std**2
        self.prior_std = float(prior_std)
        self.drift_var = float(drift_std) ** 2
        self.model_var = float(model_std) ** 2
        self.loaded_n = float(loaded_n)
        self._coefficients = self.geometry.distance_coefficients  # (12, n_primitives)
        # Each primitive's load cell (-1: a fixture without one, whose contacts nothing
        # tells loaded: never measured).
        cells = self.geometry.primitive_cells
        self._n_cells = len(self.geometry.load_cells)
        self._rows: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        for f in self.catalogue.formations:
            idx = np.array([self.geometry.index[p] for p in f.primitives], dtype=int)
            cell = np.array([int(cells[i]) for i in idx], dtype=int)
            expected = np.array(
                [float(gaps.get((f.id, p), default_gap_m)) for p in f.primitives], float
            )
            self._rows[f.id] = (idx, cell, expected)
        # Per formation: whether it has a primitive on each load cell's fixture (a sample
        # whose loaded fixtures it does not touch gives no measurement).
        self._sides = {
            fid: tuple(bool((c == k).any()) for k in range(self._n_cells))
            for fid, (_, c, _) in self._rows.items()
        }
        self._eye2 = np.eye(2)
        # The measured primitives' coefficients, expected gaps and model noise, by
        # (formation, which load cells are loaded).
        self._selected: dict[tuple[str, tuple[bool, ...]], tuple[np.ndarray, ...]] = {}

    def initial(self) -> OffsetEstimate:
        """The prior: no offset, ``prior_std`` in each direction."""
        return OffsetEstimate(np.zeros(2), np.eye(2) * self.prior_std**2, 0)

    def measurement(
        self, pose: Sequence[float], formation: str, forces: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The gaps of ``formation``'s loaded primitives at the sensed pose.

        Parameters
        ----------
        pose
            Sensed (x m, y m, θ rad, δ m).
        formation
            The recognised formation's id.
        forces
            Sensed force on each load cell's fixture, (x, y) per cell in the geometry's
            ``load_cells`` order (the spindle's: left x, y, right x, y), N, shape (2 n,).

        Returns
        -------
        (z, H, R) or None
            Gaps less their expected values ``z`` (m, shape (n,)), their Jacobian with
            respect to the offset ``H`` (shape (n, 2)) and noise covariance ``R`` (m²,
            shape (n, n), one sample's); ``None`` when the formation has no loaded
            primitive (or is unknown, or the signals are not finite).
        """
        rows = self._rows.get(formation)
        if rows is None or rows[0].size == 0:
            return None
        f = np.asarray(forces, float)
        values = f.tolist()
        if len(values) != 2 * self._n_cells:
            raise ValueError(
                f"forces must be 2 per load cell ({2 * self._n_cells}), got {len(values)}"
            )
        # A NaN force reads unloaded; the finiteness test below returns None for it anyway.
        loaded = tuple(
            math.hypot(values[2 * k], values[2 * k + 1]) > self.loaded_n
            for k in range(self._n_cells)
        )
        has = self._sides[formation]
        if not any(a and b for a, b in zip(loaded, has)):
            return None  # no primitive on a loaded fixture
        q = np.asarray(pose, float)
        if not (all(map(math.isfinite, q.tolist())) and all(map(math.isfinite, values))):
            return None
        key = (formation, loaded)
        selected = self._selected.get(key)
        if selected is None:  # a pure function of the key: kept, not state
            idx, cell, expected = rows
            keep = np.array([c >= 0 and loaded[c] for c in cell.tolist()], dtype=bool)
            idx, expected = idx[keep], expected[keep]
            selected = self._selected[key] = (
                self._coefficients[:, idx],
                expected,
                self.model_var * np.eye(len(idx)),
            )
        coefficients, expected, model_cov = selected
        features = np.array(TaskGeometry.distance_features(q))
        z = features @ coefficients - expected
        jac = (TaskGeometry.feature_jacobian(q) @ coefficients).T  # (n, 4)
        # The supports at +Δ: the gap at the true pose is d(q_s) - ∂d/∂(x, y) Δ.
        h = jac[:, :2]
        r = (jac * self.pose_var) @ jac.T + model_cov
        return z, h, r

    def update(
        self,
        estimate: OffsetEstimate,
        pose: Sequence[float],
        formation: str,
        forces: Sequence[float],
        dt: float,
    ) -> OffsetEstimate:
        """One sensor sample: predict over ``dt`` s, then correct with the formation's gaps.

        Returns the new estimate (``estimate`` is not changed).
        """
        m = self.measurement(pose, formation, forces)
        p = estimate.covariance + self._eye2 * (self.drift_var * max(float(dt), 0.0))
        corrected = None if m is None else self._correct(estimate.offset, p, m)
        if corrected is None:
            return OffsetEstimate(estimate.offset, p, estimate.used)
        return OffsetEstimate(*corrected, estimate.used + 1)

    def update_vector(
        self,
        state: np.ndarray,
        pose: Sequence[float],
        formation: str,
        forces: Sequence[float],
        dt: float,
    ) -> np.ndarray:
        """:meth:`update` on the vector form of :meth:`OffsetEstimate.to_vector`.

        ``from_vector(update_vector(v, ...))`` equals ``update(from_vector(v), ...)`` to the
        bit; a sample that gives no measurement costs no array work.

        Parameters
        ----------
        state
            (Δx, Δy, Pxx, Pxy, Pyy, used), shape (6,) (not changed).
        pose, formation, forces, dt
            As :meth:`update`.

        Returns
        -------
        numpy.ndarray, shape (6,)
            The new estimate's vector.
        """
        dx, dy, pxx, pxy, pyy, used = np.asarray(state, float).tolist()
        m = self.measurement(pose, formation, forces)
        c = self.drift_var * max(float(dt), 0.0)
        if m is not None:
            cov = np.array([[pxx, pxy], [pxy, pyy]])
            p = cov + self._eye2 * c
            corrected = self._correct(np.array([dx, dy]), p, m)
            if corrected is not None:
                offset, p = corrected
                return np.array([*offset, p[0, 0], p[0, 1], p[1, 1], float(int(used) + 1)])
        # As ``covariance + eye(2) * c``: the off-diagonal adds 0.0.
        return np.array([dx, dy, pxx + c, pxy + 0.0, pyy + c, float(int(used))])

    def _correct(
        self,
        offset: np.ndarray,
        p: np.ndarray,
        m: tuple[np.ndarray, np.ndarray, np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The Kalman correction of (``offset``, predicted covariance ``p``) by the
        measurement ``m``; ``None`` when it is gated out or singular."""
        z, h, r = m
        innovation = z - h @ offset
        hph = h @ p @ h.T
        try:
            # Gate on one sample's noise; weigh as one of ``correlated_samples``.
            chi2 = float(innovation @ np.linalg.solve(hph + r, innovation))
            if chi2 > _CHI2_999[min(len(z), len(_CHI2_999)) - 1]:
                return None
            r = r * self.correlated_samples
            gain = p @ h.T @ np.linalg.inv(hph + r)
        except np.linalg.LinAlgError:
            return None
        # np.clip's bounds, as its ufunc computes them (NaN propagates).
        offset = np.minimum(
            np.maximum(offset + gain @ innovation, -self.max_offset), self.max_offset
        )
        i_kh = self._eye2 - gain @ h
        p = i_kh @ p @ i_kh.T + gain @ r @ gain.T  # Joseph form: stays symmetric, positive
        return offset, p

    @staticmethod
    def corrected(pose: Sequence[float], estimate: OffsetEstimate) -> np.ndarray:
        """The sensed pose relative to the supports where they are estimated, shape (4,)."""
        q = np.array(pose, float)
        q[:2] -= estimate.offset
        return q


def demonstrated_gaps(
    recordings: Sequence,
    labels: Sequence[Sequence[str]],
    catalogue: FormationCatalogue | None = None,
    geometry: TaskGeometry | None = None,
    *,
    loaded_n: float = 0.8,
    min_samples: int = 50,
) -> dict[tuple[str, str], float]:
    """The mean gap of each formation's loaded contacts in demonstrations, m.

    Parameters
    ----------
    recordings
        :class:`~hds_pbd.recording.Recording` objects (their sensed pose and forces are
        read), taken with the supports where the model has them.
    labels
        The recognised formation at every sample of each recording.
    loaded_n
        A contact counts while the sensed force on its load cell's fixture exceeds this, N
        (a fixture without a load cell: never).
    min_samples
        Pairs seen loaded in fewer samples are left out.

    Returns
    -------
    dict
        ``{(formation id, primitive label): mean signed distance at the sensed pose}``.
    """
    catalogue = catalogue or load_spindle_catalogue()
    g = geometry or TaskGeometry()
    sums: dict[tuple[str, str], list[float]] = {}
    by_id = {f.id: f for f in catalogue.formations}
    if len(labels) != len(recordings):
        raise ValueError(f"{len(recordings)} recordings but {len(labels)} label sequences")
    for rec, lab in zip(recordings, labels):
        if len(lab) != len(rec.times):
            raise ValueError(
                f"recording {rec.source or ''} has {len(rec.times)} samples but {len(lab)} labels"
            )
        d, _ = g.distances(rec.poses)
        load = np.stack(
            [
                np.hypot(rec.forces[:, 2 * c], rec.forces[:, 2 * c + 1])
                for c in range(len(g.load_cells))
            ],
            1,
        )
        cells = g.primitive_cells
        for k, fid in enumerate(lab):
            f = by_id.get(str(fid))
            if f is None:
                continue
            for p in f.primitives:
                i = g.index[p]
                if cells[i] >= 0 and load[k, cells[i]] > loaded_n:
                    acc = sums.setdefault((f.id, p), [0.0, 0])
                    acc[0] += float(d[k, i])
                    acc[1] += 1
    return {key: total / n for key, (total, n) in sums.items() if n >= min_samples}
