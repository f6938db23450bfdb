"""Scoring a Process Monitor against the ground truth: per-event delays, and the bound an
ideal detector sets on how soon an event can be read from the sensors.

Used by the monitor benchmarks (``scripts/bench_monitor.py``); plain numpy, no Drake.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import cache
from typing import Any

import numpy as np

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.metrics import events, ideal_detection_delay
from hds_pbd.recording import Recording, make_recording

__all__ = [
    "BENCHMARK_NOISE",
    "BOUND_TARGET_S",
    "BOUND_TREND_SAMPLES",
    "BOUND_Z",
    "EARLY_S",
    "force_changes",
    "every_nth",
    "ideal_bounds",
    "per_event",
    "pose_evidence",
    "spindle_labeller",
]

BENCHMARK_NOISE = {"pose_std": [5e-4, 5e-4, math.radians(0.5), 2e-4], "force_std": 0.2}
"""The loop's sensor noise, which the benchmarks simulate: 0.5 mm, 0.5°, 0.2 mm on δ (m,
rad), 0.2 N."""


@cache
def spindle_labeller() -> FormationLabeller:
    """The ground-truth labeller of the shipped spindle catalogue (loaded once)."""
    return FormationLabeller(load_spindle_catalogue())


#: How long before a true event a recognised one to the same formation counts as early, s.
EARLY_S = 0.05


def per_event(match: Any) -> list[tuple[str, float | None, bool]]:
    """Per true event: its kind (``from -> to`` labels), its delay (s, ``None`` when
    missed) and, when missed, whether the same change was recognised up to
    :data:`EARLY_S` before it (a missed and a spurious event in the counts)."""
    label = spindle_labeller().catalogue.by_id
    out = []
    for event, delay in zip(match.true_events, match.delays_s):
        kind = f"{label(event.source).label} -> {label(event.target).label}"
        early = delay is None and any(
            r.target == event.target and event.t - EARLY_S <= r.t < event.t
            for r in match.recognised_events
        )
        out.append((kind, delay, early))
    return out


#: Thresholds of the ideal detector (``--bound``), in noise standard deviations. At 4, a
#: one-sided Gaussian test is wrong with probability 3e-5: about once per 37 s of samples
#: at 1 kHz, one test a sample.
BOUND_Z = (3.0, 4.0, 5.0)
#: The delay target the bound is read against, s.
BOUND_TARGET_S = 0.010
#: Samples before an event that set the linear trend it is also measured from.
BOUND_TREND_SAMPLES = 20


def force_changes(forces: np.ndarray, k0: int, n: int) -> np.ndarray:
    """The noise-free support forces' change at an event at sample ``k0``, shape (n,), N:
    per sample the larger of its distance from the last force before the event and from
    the straight-line trend of the :data:`BOUND_TREND_SAMPLES` before it (so that the
    change is never understated, and the bound stays a lower bound)."""
    after = forces[k0 : k0 + n]
    if k0 == 0:
        return np.linalg.norm(after, axis=1)
    steady = np.linalg.norm(after - forces[k0 - 1], axis=1)
    before = forces[max(0, k0 - BOUND_TREND_SAMPLES) : k0]
    if len(before) < 2:
        return steady
    x = np.arange(-len(before), 0)
    slope, offset = np.polyfit(x, before, 1)
    trend = np.linalg.norm(after - (offset + np.outer(np.arange(len(after)), slope)), axis=1)
    return np.maximum(steady, trend)


def pose_evidence(
    poses: np.ndarray,
    k0: int,
    n: int,
    changed: set[str],
    noise: Mapping[str, Any] = BENCHMARK_NOISE,
) -> np.ndarray:
    """How far past the truth's contact threshold the primitives that an event at sample
    ``k0`` adds or removes are, in the pose sensor's standard deviations of their distance,
    per sample from ``k0`` on, shape (n,) (root of the sum of squares over the primitives:
    as if their errors were independent, which overstates the evidence, never understates
    it)."""
    labeller = spindle_labeller()
    geometry = labeller.geometry
    rows = [geometry.index[p] for p in sorted(changed)]
    if not rows:
        return np.zeros(len(poses[k0 : k0 + n]))
    d, _ = geometry.distances(poses[k0 : k0 + n])
    jac = geometry.jacobian(poses[k0], np.array(rows))
    sigma = np.sqrt((jac * np.asarray(noise["pose_std"])) ** 2 @ np.ones(4))
    past = (d[:, rows] - labeller.gap) / sigma
    return np.sqrt(np.sum(past * past, axis=1))


def ideal_bounds(
    rec: Recording,
    forces: np.ndarray,
    poses: np.ndarray,
    noise: Mapping[str, Any] = BENCHMARK_NOISE,
) -> list[tuple]:
    """Per true event of ``rec``: its kind; the ideal detector's delays (s, ``None`` when
    never) at each of :data:`BOUND_Z`, from the load cells alone and from the load cells
    and the pose sensor (see :func:`pose_evidence`); and the force noise (N) at which the
    load cells alone would let it read the event within :data:`BOUND_TARGET_S` at z = 4.
    ``forces`` and ``poses`` are the noise-free readings, shapes (n, 4)."""
    label = spindle_labeller().catalogue.by_id
    sigma = noise["force_std"]
    dt = float(np.median(np.diff(rec.times)))
    within = int(round(BOUND_TARGET_S / dt))
    n = int(round(0.5 / dt))
    out = []
    for event in events(rec.times, rec.truth):
        k0 = int(np.searchsorted(rec.times, event.t))
        change = force_changes(forces, k0, n)
        source, target = label(event.source), label(event.target)
        moved = pose_evidence(poses, k0, n, set(source.primitives) ^ set(target.primitives), noise)
        both = np.sqrt((change / sigma) ** 2 + moved**2)
        force_only = [ideal_detection_delay(change, sigma, z, dt) for z in BOUND_Z]
        with_pose = [ideal_detection_delay(both, 1.0, z, dt) for z in BOUND_Z]
        needed = float(np.sqrt(np.sum(change[:within] ** 2)) / 4.0)
        out.append((f"{source.label} -> {target.label}", force_only, with_pose, needed))
    return out


def every_nth(rec: Recording, n: int) -> Recording:
    """The samples of a recording at whole multiples of ``n`` ms.

    What a Process Monitor updated every ``n`` ms reads of 1 kHz sensors (the closed loop's
    monitor, ``n = 5``, reads the latest sample at each update).

    Parameters
    ----------
    rec : Recording
        The recording, times in s.
    n : int
        The period of the reading, ms (>= 1).

    Returns
    -------
    Recording
        The samples at t = k·n ms, with their truth, header and source.
    """
    if n < 1:
        raise ValueError(f"every_nth: n must be >= 1 ms, got {n}")
    k = np.flatnonzero(np.abs(rec.times * 1e3 / n - np.round(rec.times * 1e3 / n)) < 1e-6)
    truth = None if rec.truth is None else [rec.truth[i] for i in k]
    return make_recording(
        rec.times[k], rec.poses[k], rec.forces[k], truth=truth, header=rec.header, source=rec.source
    )
