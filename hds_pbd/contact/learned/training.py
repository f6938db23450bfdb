"""Labelled training data for the learned monitor: synthetic samples over every formation
and recordings with a ``truth`` column."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    FormationCatalogue,
    Projector,
    load_spindle_catalogue,
)
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.learned.features import _check_alpha, context_reference
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.errors import InputError

if TYPE_CHECKING:
    from hds_pbd.recording import Recording


@dataclass(frozen=True)
class LabelledSamples:
    """Sensed samples with the formation in force at each.

    Attributes
    ----------
    poses
        Sensed poses (x m, y m, θ rad, δ m), shape (n, 4).
    forces
        Sensed load cell forces (x, y of each in turn), N, shape (n, 2 n_cells).
    labels
        Formation ids, length n.
    true_poses
        The poses before sensor noise, shape (n, 4) (the sensed ones for recordings).
    true_forces
        The forces before sensor noise, N, shape (n, 2 n_cells) (the sensed ones for
        recordings).
    previous_poses, previous_forces
        The sensed sample before each one (the temporal context), shapes (n, 4) and
        (n, 2 n_cells); ``None``:
        each sample's own (no change).
    weights
        Each sample's weight in the training loss, shape (n,); ``None``: all 1.
    """

    poses: np.ndarray
    forces: np.ndarray
    labels: tuple[str, ...]
    true_poses: np.ndarray
    true_forces: np.ndarray
    previous_poses: np.ndarray | None = None
    previous_forces: np.ndarray | None = None
    weights: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.labels)

    def previous(self) -> tuple[np.ndarray, np.ndarray]:
        """The previous sensed pose and forces of every sample, shapes (n, 4), (n, 2 n_cells)."""
        qp = self.poses if self.previous_poses is None else self.previous_poses
        fp = self.forces if self.previous_forces is None else self.previous_forces
        return qp, fp

    def sample_weights(self) -> np.ndarray:
        """:attr:`weights`, or ones, shape (n,)."""
        return np.ones(len(self)) if self.weights is None else np.asarray(self.weights, float)

    def reweighted(self, factor: float) -> LabelledSamples:
        """The same samples with every weight multiplied by ``factor`` (>= 0)."""
        return replace(self, weights=self.sample_weights() * float(factor))

    @staticmethod
    def concatenate(parts: Iterable[LabelledSamples]) -> LabelledSamples:
        """One set holding every sample of ``parts``, in order."""
        parts = list(parts)
        if not parts:
            empty = np.zeros((0, 4))
            return LabelledSamples(empty, empty, (), empty, empty)
        context = any(p.previous_poses is not None for p in parts)
        weighted = any(p.weights is not None for p in parts)
        prev = [p.previous() for p in parts]
        return LabelledSamples(
            poses=np.concatenate([p.poses for p in parts]),
            forces=np.concatenate([p.forces for p in parts]),
            labels=tuple(label for p in parts for label in p.labels),
            true_poses=np.concatenate([p.true_poses for p in parts]),
            true_forces=np.concatenate([p.true_forces for p in parts]),
            previous_poses=np.concatenate([q for q, _ in prev]) if context else None,
            previous_forces=np.concatenate([f for _, f in prev]) if context else None,
            weights=np.concatenate([p.sample_weights() for p in parts]) if weighted else None,
        )


def contact_forces(
    geometry: TaskGeometry,
    pose: np.ndarray,
    primitives: Sequence[str],
    rng: np.random.Generator,
    magnitude: tuple[float, float] = (0.5, 8.0),
) -> np.ndarray:
    """Load cell forces of a formation: one force per primitive inside its friction cone.

    Parameters
    ----------
    pose
        The true pose, shape (4,).
    primitives
        The formation's primitive labels.
    magnitude
        Range of each contact force's magnitude, N (uniform).

    Returns
    -------
    numpy.ndarray
        x, y of each load cell in turn (:attr:`TaskGeometry.load_cells
        <hds_pbd.contact.geometry.TaskGeometry>`; the spindle's: left x, left y, right x,
        right y), N, shape (2 n_cells,); zero on an untouched load cell. A contact on a
        fixture without a load cell is drawn but sensed by no force.
    """
    out = np.zeros(2 * len(geometry.load_cells))
    mu = geometry.friction
    for label in primitives:
        n, t = geometry.force_directions(pose, label)
        u = rng.uniform(-mu, mu)
        f = rng.uniform(*magnitude) * (n + u * t) / math.sqrt(1.0 + u * u)
        cell = int(geometry.primitive_cells[geometry.index[label]])
        if cell >= 0:
            out[2 * cell : 2 * cell + 2] += f
    return out


_JITTER_SCALES = (1.0, 0.4, 0.15, 0.05)


def _formation_poses(
    geometry: TaskGeometry,
    projector: Projector,
    labeller: FormationLabeller,
    fid: str,
    member: tuple[str, ...],
    witness: np.ndarray,
    n: int,
    rng: np.random.Generator,
    jitter: np.ndarray,
    overlap: tuple[float, float],
) -> list[np.ndarray]:
    """Up to ``n`` true poses in one member set of formation ``fid``, spread by a random walk.

    Each pose found exactly in contact is then sunk into its contacts by a random overlap
    (one Gauss-Newton step); it is kept sunk where the labeller still gives ``fid``.
    """
    rows = [geometry.index[label] for label in member]
    free_delta = any(geometry.primitives[r].involves_head for r in rows)
    sides = {geometry.primitives[r].side for r in rows}
    want = frozenset(member)
    pool: list[np.ndarray] = []
    w = np.asarray(witness, dtype=float)
    bases = [w]
    for attempt in range(10 * n):
        if len(pool) >= n:
            break
        base = bases[int(rng.integers(len(bases)))]
        # Large steps spread the poses; small ones find the tight formations. The first
        # attempt is the witness itself, so that no formation goes without samples.
        scale = _JITTER_SCALES[int(rng.integers(len(_JITTER_SCALES)))] if attempt else 0.0
        step = jitter * scale
        p = projector.project(base + rng.normal(0.0, step), rows)
        if p is None:
            continue
        if frozenset(geometry.primitives[r].label for r in projector.active_rows(p)) != want:
            continue
        if labeller.label(p, sides) != fid:
            continue
        bases.append(p)
        if overlap[1] > 0.0:
            jac = geometry.jacobian(p, np.array(rows))
            if not free_delta:
                jac[:, 3] = 0.0
            depth = rng.uniform(overlap[0], overlap[1], len(rows))
            dq, *_ = np.linalg.lstsq(jac, -depth, rcond=None)
            sunk = p + dq
            if (
                geometry.penetration(sunk) <= 2.0 * overlap[1]
                and labeller.label(sunk, sides) == fid
            ):
                p = sunk
        pool.append(p)
    return pool


def synthetic_training_set(
    catalogue: FormationCatalogue | None = None,
    *,
    geometry: TaskGeometry | None = None,
    noise: NoiseModel | None = None,
    poses_per_formation: int = 60,
    draws_per_pose: int = 4,
    no_contact: int | None = None,
    formations: Iterable[str] | None = None,
    seed: int = 0,
    jitter: Sequence[float] = (0.006, 0.006, 0.08, 0.004),
    overlap: tuple[float, float] = (0.0, 1e-3),
    context_alpha: float = 1.0,
) -> LabelledSamples:
    """Labelled synthetic samples spread over every formation, with sensor noise.

    For each formation (each member primitive set of the seated state), true poses are
    projected onto its primitives from jittered witnesses (a random walk from the catalogue's
    witness) and kept when exactly its primitives are in contact and the ground-truth
    labeller agrees. Each pose is drawn ``draws_per_pose`` times with fresh forces (one per
    primitive, inside its friction cone, 0.5-8 N; none on a load cell it does not touch) and
    fresh sensor noise; a formation where few poses were found has more draws per pose, so
    that every formation weighs about the same. Compliant contact sinks in: each contact pose
    is moved into its contacts by a random ``overlap`` where the labeller still agrees.
    No-contact samples are contact poses pushed a little away (and the start pose jittered),
    with zero force before noise. The spindle is taken as held still: each sample's
    previous sample (the temporal context) is another noise draw of the same true one.

    Parameters
    ----------
    catalogue
        The task's formations (default: the shipped spindle catalogue).
    noise
        The sensor noise added (default: 0.5 mm, 0.5°, 0.2 mm for δ, 0.2 N).
    poses_per_formation
        Distinct true poses per formation (fewer where projection rarely succeeds).
    draws_per_pose
        Force and noise draws per pose.
    no_contact
        Number of no-contact samples (default: ``3 × poses_per_formation × draws_per_pose``).
    formations
        Only these formation ids (default: all); no contact is included when listed.
    seed
        Random seed; the set is deterministic for a given seed.
    jitter
        Standard deviations of the random walk (x m, y m, θ rad, δ m).
    overlap
        Range of each contact's overlap, m (uniform); ``(0, 0)`` keeps exact contact.
    context_alpha
        The temporal context's reference (see :func:`context_reference`): for a spindle
        held still, the true sample plus ``sqrt(alpha / (2 - alpha))`` of the noise.
    """
    context_scale = math.sqrt(_check_alpha(context_alpha) / (2.0 - context_alpha))
    cat = catalogue or load_spindle_catalogue()
    g = geometry or TaskGeometry()
    model = noise or NoiseModel()
    rng = np.random.default_rng(seed)
    projector = Projector(g, cat.tol)
    labeller = FormationLabeller(cat, g)
    wanted = None if formations is None else {str(f) for f in formations}
    jit = np.asarray(jitter, dtype=float)
    true_poses, forces, labels = [], [], []
    contact_pool: list[np.ndarray] = []
    for f in cat.formations:
        if f.id == NO_CONTACT_ID or (wanted is not None and f.id not in wanted):
            continue
        members = f.members or (f.primitives,)
        per = max(1, math.ceil(poses_per_formation / len(members)))
        for member in members:
            pool = _formation_poses(
                g, projector, labeller, f.id, member, np.array(f.witness), per, rng, jit, overlap
            )
            contact_pool.extend(pool)
            draws = draws_per_pose * min(8, max(1, round(per / max(len(pool), 1))))
            for p in pool:
                for _ in range(draws):
                    true_poses.append(p)
                    forces.append(contact_forces(g, p, member, rng))
                    labels.append(f.id)
    if wanted is None or NO_CONTACT_ID in wanted:
        count = 3 * poses_per_formation * draws_per_pose if no_contact is None else no_contact
        start = np.array(g.start_pose, dtype=float)
        made = 0
        while made < count:
            if contact_pool and rng.random() < 0.8:
                base = contact_pool[int(rng.integers(len(contact_pool)))]
                q = base + rng.normal(0.0, [3e-3, 3e-3, 0.03, 0.0])
            else:
                q = start + rng.normal(0.0, [0.03, 0.02, 0.3, 0.0])
            q[3] = min(max(q[3], 0.0), g.cap_travel)
            if g.penetration(q) > 0.0:
                continue
            true_poses.append(q)
            forces.append(np.zeros(2 * len(g.load_cells)))
            labels.append(NO_CONTACT_ID)
            made += 1
    q_true = np.array(true_poses, dtype=float).reshape(-1, 4)
    f_true = np.array(forces, dtype=float).reshape(-1, 2 * len(g.load_cells))
    sensed_q = q_true + rng.normal(0.0, model.pose_std, size=q_true.shape)
    sensed_f = f_true + rng.normal(0.0, model.force_std, size=f_true.shape)
    # The spindle held still: the previous sample is another noise draw of the same one.
    prev_q = q_true + context_scale * rng.normal(0.0, model.pose_std, size=q_true.shape)
    prev_f = f_true + context_scale * rng.normal(0.0, model.force_std, size=f_true.shape)
    return LabelledSamples(sensed_q, sensed_f, tuple(labels), q_true, f_true, prev_q, prev_f)


_TRUE_POSE_COLUMNS = ("truth_x", "truth_y", "truth_theta", "truth_delta")


def _training_arrays(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """A training recording's sensed poses (n, 4) and forces (n, 2 n_cells), its true poses
    (the sensed ones where it has no ``truth_*`` columns) and whether it has them.

    Raises
    ------
    InputError
        Naming a recording without a ``truth`` column.
    """
    if rec.truth is None:
        raise InputError(
            "a training recording needs a truth column", source=rec.source or "recording"
        )
    poses = np.array(rec.poses, dtype=float)
    forces = np.array(rec.forces, dtype=float)
    columns = set(rec.frame.columns) if rec.frame is not None else set()
    have_true = all(c in columns for c in _TRUE_POSE_COLUMNS)
    true_q = rec.frame[list(_TRUE_POSE_COLUMNS)].to_numpy(dtype=float) if have_true else poses
    return poses, forces, true_q, have_true


def recording_training_set(
    recordings: Iterable[Recording],
    *,
    draws: int = 1,
    offset: float = 0.0,
    offset_fraction: float = 0.5,
    force_jitter: float = 0.0,
    seed: int = 0,
    context_alpha: float = 1.0,
) -> LabelledSamples:
    """Labelled samples from recorded demonstrations with a ``truth`` column.

    Each recording gives its samples as recorded (draw 0) and ``draws - 1`` augmented
    copies. An augmented copy has fresh pose noise where the recording has the true pose
    (columns ``truth_x, truth_y, truth_theta, truth_delta``; the noise its header declares,
    else the task's default), else extra noise of that size on the sensed pose; extra
    force noise of ``force_jitter`` N; and, with probability ``offset_fraction``, a support
    calibration offset: the whole copy's sensed x and y shifted by one uniform draw in
    ``[-offset, offset]`` m each, the labels unchanged (as when the supports sit off
    their nominal place relative to the sensor frame), so that the monitor learns to lean
    on the forces. The temporal context (:attr:`LabelledSamples.previous_poses`) is the
    copy's own previous sample.

    Parameters
    ----------
    recordings
        :class:`hds_pbd.recording.Recording` objects; each must have ``truth``.
    draws
        Copies per recording (>= 1), the first as recorded.
    offset
        Largest calibration offset, m (>= 0).
    offset_fraction
        Probability that an augmented copy is offset, in [0, 1].
    force_jitter
        Extra force noise of augmented copies, N (>= 0).
    seed
        Random seed; the set is deterministic for given recordings and seed.
    context_alpha
        The temporal context's reference, in (0, 1] (see :func:`context_reference`).

    Raises
    ------
    InputError
        Naming a recording without a ``truth`` column.
    """
    alpha = _check_alpha(context_alpha)
    rng = np.random.default_rng(seed)
    parts = []
    for rec in recordings:
        poses, forces, true_q, have_true = _training_arrays(rec)
        pose_std = NoiseModel.from_dict(rec.header.get("noise")).pose_std
        for k in range(max(1, int(draws))):
            if k == 0:
                q, f = poses, forces
            else:
                base = true_q if have_true else poses
                q = base + rng.normal(0.0, pose_std, size=poses.shape)
                f = forces + rng.normal(0.0, force_jitter, size=forces.shape)
                if offset > 0.0 and rng.random() < offset_fraction:
                    q = q.copy()
                    q[:, :2] += rng.uniform(-offset, offset, 2)
            qp = context_reference(q, alpha)
            fp = context_reference(f, alpha)
            parts.append(LabelledSamples(q, f, tuple(rec.truth), true_q, forces, qp, fp))
    return LabelledSamples.concatenate(parts)
