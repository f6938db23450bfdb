"""Scoring a recognised contact-state sequence against the ground truth.

Plain functions on label sequences (one label per sample) and event lists, no Drake:

- :func:`accuracy`: the fraction of samples labelled as the truth;
- :func:`confusion_table`: counts, truth rows x recognised columns;
- :func:`state_path` and :func:`events`: the visits and the changes of a sequence;
- :func:`path_agrees`: whether a recognised state path is the truth's, up to the truth's
  brief visits (which it may show or leave out);
- :func:`path_differences`: the truth's visits a recognised state path leaves out (with how
  long each lasted) and the visits it shows that the truth does not have;
- :func:`match_events`: each true event paired with the first recognised event into the same
  formation at or after it, within a window; the delays, their median, the missed true events
  and the spurious recognised ones;
- :func:`ideal_detection_delay`: how soon a detector could tell a known change of a signal
  from white sensor noise (a lower bound on the delay of a monitor that expects nothing);
- :func:`ideal_accuracy`: the per-sample accuracy of a detector right everywhere but while it
  waits for each event (with the ideal delays: the bound of a monitor that expects nothing).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

DEFAULT_WINDOW_S = 0.5
"""How late (s) a recognised event may come and still count as detecting a true one."""


class Event(NamedTuple):
    """A change of contact formation: at time ``t`` (s) from ``source`` to ``target``."""

    t: float
    source: str
    target: str


def _check_pair(truth: Sequence[Any], recognised: Sequence[Any]) -> None:
    if len(truth) != len(recognised):
        raise ValueError(
            f"truth and recognised differ in length: {len(truth)} and {len(recognised)} samples"
        )
    if len(truth) == 0:
        raise ValueError("no samples to score")


def accuracy(truth: Sequence[Any], recognised: Sequence[Any]) -> float:
    """Per-sample accuracy: the fraction of samples where ``recognised`` equals ``truth``.

    Parameters
    ----------
    truth, recognised
        One label per sample; same length n >= 1.

    Returns
    -------
    float
        In [0, 1].

    Raises
    ------
    ValueError
        On sequences of different lengths, or empty ones.
    """
    _check_pair(truth, recognised)
    hits = sum(a == b for a, b in zip(truth, recognised))
    return hits / len(truth)


def confusion_table(
    truth: Sequence[Any], recognised: Sequence[Any], labels: Sequence[Any] | None = None
) -> pd.DataFrame:
    """Sample counts of every (true, recognised) pair.

    Parameters
    ----------
    truth, recognised
        One label per sample; same length n >= 1.
    labels
        The labels of both axes, in this order; by default every label that occurs, in order
        of first appearance in ``truth`` and then in ``recognised``, the rows keeping those
        that occur in ``truth`` and the columns those that occur in ``recognised``, so that a
        label has the same rank on both axes.

    Returns
    -------
    pandas.DataFrame
        Integer counts; index named ``"truth"``, columns named ``"recognised"``; the counts
        sum to n. Correct samples are where the row label equals the column label.

    Raises
    ------
    ValueError
        On sequences of different lengths, empty ones, or a label missing from ``labels``.
    """
    _check_pair(truth, recognised)
    if labels is None:
        order = list(dict.fromkeys([*truth, *recognised]))
        true_set, rec_set = set(truth), set(recognised)
        rows = [label for label in order if label in true_set]
        cols = [label for label in order if label in rec_set]
    else:
        rows = cols = list(dict.fromkeys(labels))
        missing = [x for x in dict.fromkeys([*truth, *recognised]) if x not in set(rows)]
        if missing:
            raise ValueError(f"labels {missing!r} occur but are not in the given labels")
    row_of = {label: k for k, label in enumerate(rows)}
    col_of = {label: k for k, label in enumerate(cols)}
    counts = np.zeros((len(rows), len(cols)), dtype=np.int64)
    for a, b in zip(truth, recognised):
        counts[row_of[a], col_of[b]] += 1
    return pd.DataFrame(
        counts,
        index=pd.Index(rows, name="truth", dtype=object),
        columns=pd.Index(cols, name="recognised", dtype=object),
    )


def state_path(
    labels: Sequence[Any],
    times: Sequence[float] | np.ndarray | None = None,
    min_visit_s: float = 0.0,
) -> list[Any]:
    """The visits of a label sequence: consecutive repeats merged (``AABBA`` -> ``ABA``).

    Parameters
    ----------
    labels
        One label per sample.
    times
        Sample times, s, same length (needed only with ``min_visit_s``).
    min_visit_s
        Visits shorter than this (from their first sample to the next visit's first
        sample, s) are left out, and the repeats that leaves merged; the last visit is
        always kept. For instance the ground truth's brief visits, which no monitor that
        confirms a change over several samples can see.

    Raises
    ------
    ValueError
        When ``min_visit_s`` is negative or not finite, or is positive without ``times`` of
        the labels' length.
    """
    if not (math.isfinite(min_visit_s) and min_visit_s >= 0):
        raise ValueError(f"min_visit_s must be finite and >= 0, got {min_visit_s!r}")
    runs: list[tuple[Any, int]] = []
    for k, label in enumerate(labels):
        if not runs or label != runs[-1][0]:
            runs.append((label, k))
    if min_visit_s > 0:
        if times is None or len(times) != len(labels):
            raise ValueError("min_visit_s needs the sample times, one per label")
        t = np.asarray(times, dtype=float)
        kept = [
            label
            for i, (label, k) in enumerate(runs)
            if i == len(runs) - 1 or t[runs[i + 1][1]] - t[k] >= min_visit_s
        ]
        runs = [(label, 0) for label in kept]
    path: list[Any] = []
    for label, _ in runs:
        if not path or label != path[-1]:
            path.append(label)
    return path


def _visits(
    truth: Sequence[Any], times: Sequence[float] | np.ndarray
) -> tuple[list[Any], list[float]]:
    """The truth's visits: their labels and durations (s, from a visit's first sample to
    the next visit's first; the last visit's to its own last sample)."""
    if len(times) != len(truth):
        raise ValueError(f"{len(times)} times for {len(truth)} truth labels")
    t = np.asarray(times, dtype=float)
    starts = [k for k in range(len(truth)) if k == 0 or truth[k] != truth[k - 1]]
    ends = [*starts[1:], len(truth) - 1]
    return [truth[k] for k in starts], [float(t[e] - t[s]) for s, e in zip(starts, ends)]


def path_agrees(
    truth: Sequence[Any],
    times: Sequence[float] | np.ndarray,
    path: Sequence[Any],
    brief_s: float = 0.025,
) -> bool:
    """Whether ``path`` is the truth's state path, its brief visits shown or left out.

    Each of the truth's visits shorter than ``brief_s`` (from its first sample to the next
    visit's first sample, s; the last visit is never brief) may be in ``path`` or not; the
    others must all be there, in order, and nothing else. Leaving a visit out merges the
    visits either side of it when they are of one formation (``A B A`` -> ``A``). So
    ``brief_s=0`` is equality with :func:`state_path` of the truth, and the check is
    symmetric in the brief visits: neither seeing one nor missing it counts against.

    Parameters
    ----------
    truth
        The ground-truth label of each sample.
    times
        Sample times, s, one per label, increasing.
    path
        The recognised state path (consecutive repeats are merged).
    brief_s
        Visits of the truth shorter than this are optional, s.

    Raises
    ------
    ValueError
        When ``brief_s`` is negative or not finite, or ``times`` is not of the truth's
        length.
    """
    if not (math.isfinite(brief_s) and brief_s >= 0):
        raise ValueError(f"brief_s must be finite and >= 0, got {brief_s!r}")
    labels, durations = _visits(truth, times)
    last = len(labels) - 1
    runs = [
        (label, i < last and d < brief_s) for i, (label, d) in enumerate(zip(labels, durations))
    ]
    path = state_path(path)
    if not runs:
        return not path
    # reachable[j]: the visits taken so far can have produced exactly path[:j] (j >= 1:
    # the last one taken shows path[j - 1]); j = 0 before any is taken.
    reachable = {0}
    for label, optional in runs:
        after = set(reachable) if optional else set()
        for j in reachable:
            if j > 0 and path[j - 1] == label:
                after.add(j)  # merges with the visit before it
            elif j < len(path) and path[j] == label:
                after.add(j + 1)
        reachable = after
        if not reachable:
            return False
    return len(path) in reachable


class PathDifferences(NamedTuple):
    """How a recognised state path differs from the truth's (see :func:`path_differences`).

    ``missed``: ``(label, duration_s)`` of each of the truth's visits the path leaves out,
    in order, the duration from its first sample to the next visit's first (s; the last
    visit's to its own last sample). ``extra``: each visit of the path the truth's path
    does not have, in order.
    """

    missed: list[tuple[Any, float]]
    extra: list[Any]


def path_differences(
    truth: Sequence[Any], times: Sequence[float] | np.ndarray, path: Sequence[Any]
) -> PathDifferences:
    """The truth's visits a recognised state path misses, and the visits it adds.

    The two state paths (consecutive repeats merged) are aligned on a longest common
    subsequence of visits; among those alignments, the one that leaves out the truth's
    shortest visits (least missed time). What only the truth has is missed, what only
    ``path`` has is extra. Both are empty exactly when ``path`` is the truth's state path.

    Parameters
    ----------
    truth
        The ground-truth label of each sample.
    times
        Sample times, s, one per label, increasing.
    path
        The recognised state path (consecutive repeats are merged).

    Raises
    ------
    ValueError
        When ``times`` is not of the truth's length.
    """
    labels, durations = _visits(truth, times)
    path = state_path(path)
    n, m = len(labels), len(path)
    # cost[i][j]: (visits unmatched, missed time) aligning labels[i:] with path[j:].
    cost = [[(0, 0.0)] * (m + 1) for _ in range(n + 1)]
    for i in range(n, -1, -1):
        for j in range(m, -1, -1):
            if i == n and j == m:
                continue
            options = []
            if i < n:  # the truth's visit i missed
                c, d = cost[i + 1][j]
                options.append((c + 1, d + durations[i]))
            if j < m:  # the path's visit j extra
                c, d = cost[i][j + 1]
                options.append((c + 1, d))
            if i < n and j < m and labels[i] == path[j]:
                options.append(cost[i + 1][j + 1])
            cost[i][j] = min(options)
    missed: list[tuple[Any, float]] = []
    extra: list[Any] = []
    i = j = 0
    while i < n or j < m:
        if i < n and j < m and labels[i] == path[j] and cost[i][j] == cost[i + 1][j + 1]:
            i, j = i + 1, j + 1
        elif i < n and cost[i][j] == (cost[i + 1][j][0] + 1, cost[i + 1][j][1] + durations[i]):
            missed.append((labels[i], durations[i]))
            i += 1
        else:
            extra.append(path[j])
            j += 1
    return PathDifferences(missed, extra)


def events(times: Sequence[float] | np.ndarray, labels: Sequence[Any]) -> list[Event]:
    """The changes of a sampled label sequence.

    Parameters
    ----------
    times
        Sample times, s; shape (n,).
    labels
        One label per sample; length n.

    Returns
    -------
    list of Event
        ``Event(times[k], labels[k-1], labels[k])`` for every k >= 1 where the label
        changes, in time order.

    Raises
    ------
    ValueError
        When ``times`` and ``labels`` differ in length.
    """
    if len(times) != len(labels):
        raise ValueError(
            f"times and labels differ in length: {len(times)} and {len(labels)} samples"
        )
    return [
        Event(float(times[k]), labels[k - 1], labels[k])
        for k in range(1, len(labels))
        if labels[k] != labels[k - 1]
    ]


@dataclass(frozen=True)
class EventMatch:
    """True events paired with the recognised events that detected them.

    Attributes
    ----------
    true_events, recognised_events
        The events compared, in time order.
    matches
        For each true event, the index in ``recognised_events`` of the event that detected
        it, or ``None`` when it was missed; length of ``true_events``.
    delays_s
        For each true event, the detection delay in s (>= 0), or ``None`` when missed.
    window_s
        The matching window, s.
    """

    true_events: tuple[Event, ...]
    recognised_events: tuple[Event, ...]
    matches: tuple[int | None, ...]
    delays_s: tuple[float | None, ...]
    window_s: float

    @property
    def median_delay_s(self) -> float | None:
        """Median delay over the detected true events, s; ``None`` when none was detected."""
        found = [d for d in self.delays_s if d is not None]
        return float(statistics.median(found)) if found else None

    @property
    def missed(self) -> tuple[Event, ...]:
        """True events no recognised event detected within the window."""
        return tuple(e for e, m in zip(self.true_events, self.matches) if m is None)

    @property
    def spurious(self) -> tuple[Event, ...]:
        """Recognised events that detected no true event."""
        used = {m for m in self.matches if m is not None}
        return tuple(e for k, e in enumerate(self.recognised_events) if k not in used)


def match_events(
    true_events: Sequence[tuple[float, Any, Any]],
    recognised_events: Sequence[tuple[float, Any, Any]],
    window_s: float = DEFAULT_WINDOW_S,
) -> EventMatch:
    """Pair each true event with the recognised event that detected it.

    In time order, each true event ``(t, from, to)`` takes the first recognised event not
    already taken whose target is the same formation ``to`` and whose time lies in
    ``[t, t + window_s]``; its delay is the difference of the times. A recognised event
    detects at most one true event, so chatter (the same event recognised twice) shows as
    spurious events.

    Parameters
    ----------
    true_events, recognised_events
        ``(t, from, to)`` tuples (for instance from :func:`events`); t in s.
    window_s
        The matching window, s; finite and >= 0.

    Returns
    -------
    EventMatch
        The pairing, per-event delays, median delay, missed and spurious events.

    Raises
    ------
    ValueError
        On a negative or non-finite window.
    """
    if not (math.isfinite(window_s) and window_s >= 0):
        raise ValueError(f"window_s must be finite and >= 0, got {window_s!r}")
    true = tuple(sorted((Event(float(t), a, b) for t, a, b in true_events), key=lambda e: e.t))
    rec = tuple(sorted((Event(float(t), a, b) for t, a, b in recognised_events), key=lambda e: e.t))
    slack = 1e-9 * max(1.0, window_s)
    taken: set[int] = set()
    matches: list[int | None] = []
    delays: list[float | None] = []
    for event in true:
        found = None
        for k, candidate in enumerate(rec):
            if candidate.t > event.t + window_s + slack:
                break
            if k in taken or candidate.t < event.t or candidate.target != event.target:
                continue
            found = k
            break
        matches.append(found)
        if found is None:
            delays.append(None)
        else:
            taken.add(found)
            delays.append(rec[found].t - event.t)
    return EventMatch(
        true_events=true,
        recognised_events=rec,
        matches=tuple(matches),
        delays_s=tuple(delays),
        window_s=float(window_s),
    )


def detection_delays(
    true_events: Sequence[tuple[float, Any, Any]],
    recognised_events: Sequence[tuple[float, Any, Any]],
    window_s: float = DEFAULT_WINDOW_S,
) -> tuple[list[float | None], float | None]:
    """Per-true-event detection delays (``None`` when missed) and their median, s.

    See :func:`match_events` for the pairing.
    """
    match = match_events(true_events, recognised_events, window_s)
    return list(match.delays_s), match.median_delay_s


def spurious_events(
    true_events: Sequence[tuple[float, Any, Any]],
    recognised_events: Sequence[tuple[float, Any, Any]],
    window_s: float = DEFAULT_WINDOW_S,
) -> list[Event]:
    """Recognised events with no true counterpart in the window (see :func:`match_events`)."""
    return list(match_events(true_events, recognised_events, window_s).spurious)


def ideal_detection_delay(
    change: np.ndarray | Sequence[Sequence[float]],
    sigma: float,
    z: float,
    dt: float,
) -> float | None:
    """The earliest time after an event at which its signal change stands ``z`` σ out of
    white noise, for a detector that knows the change exactly.

    With white Gaussian noise of standard deviation ``sigma`` on every component, the best
    test of "the change has begun at sample 0" against "no change", given the samples
    0..k, is the matched filter, whose signal-to-noise ratio is
    ``sqrt(sum_i≤k |change_i|²) / sigma``. The delay returned is ``(k + 1) · dt`` for the
    first k at which that ratio reaches ``z``. A monitor that tests for the change against
    the signals going on unchanged, knowing neither its shape nor when it starts, can only
    be later: for it this is a lower bound on the delay at the same false-alarm rate. One
    that expects the event from what came before (a learned approach to a contact, say) is
    not bound by it.

    Parameters
    ----------
    change
        The noise-free signal minus its value before the event, from the event's sample on,
        shape (n,) or (n, m) (m components, each with noise ``sigma``).
    sigma
        Noise standard deviation of one component of one sample (same unit as ``change``);
        finite and > 0.
    z
        Threshold, in standard deviations; finite and > 0.
    dt
        Sample period, s; finite and > 0.

    Returns
    -------
    float or None
        Delay, s; ``None`` when the ratio never reaches ``z`` within the samples given.

    Raises
    ------
    ValueError
        On a non-positive or non-finite ``sigma``, ``z`` or ``dt``, or a non-finite change.
    """
    for name, value in (("sigma", sigma), ("z", z), ("dt", dt)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    c = np.asarray(change, dtype=float)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2:
        raise ValueError(f"change must have shape (n,) or (n, m), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("change must be finite")
    energy = np.cumsum(np.sum(c * c, axis=1))
    reached = np.flatnonzero(energy >= (z * sigma) ** 2)
    return None if reached.size == 0 else float((reached[0] + 1) * dt)


def ideal_accuracy(
    times: Sequence[float] | np.ndarray,
    event_times: Sequence[float],
    delays: Sequence[float | None],
) -> float:
    """The per-sample accuracy of a detector that is right everywhere but while it waits.

    Each true event ``i`` at ``event_times[i]`` is read ``delays[i]`` later (``None``:
    never, so its samples up to the next event are wrong); every other sample is read
    right. With the ideal detector's delays (:func:`ideal_detection_delay`) this bounds
    the per-sample accuracy any monitor that expects nothing can reach on the recording.

    Parameters
    ----------
    times
        The sample times the accuracy is counted at, s; shape (n,), increasing.
    event_times
        The true events' times, s, increasing.
    delays
        One delay per event, s (>= 0), or ``None``.

    Returns
    -------
    float
        The fraction of ``times`` outside every event's wait, in [0, 1].

    Raises
    ------
    ValueError
        When ``times`` is empty, or the events and delays differ in number, or a delay is
        negative or not finite.
    """
    t = np.asarray(times, dtype=float)
    if t.size == 0:
        raise ValueError("times must hold at least one sample")
    if len(event_times) != len(delays):
        raise ValueError(
            f"event_times and delays differ in number: {len(event_times)} and {len(delays)}"
        )
    wrong = np.zeros(t.size, dtype=bool)
    for i, (t0, d) in enumerate(zip(event_times, delays)):
        if d is not None and not (math.isfinite(d) and d >= 0):
            raise ValueError(f"delays[{i}] must be finite and >= 0 or None, got {d!r}")
        following = event_times[i + 1] if i + 1 < len(event_times) else math.inf
        end = following if d is None else min(t0 + d, following)
        wrong |= (t >= t0) & (t < end)
    return float(1.0 - wrong.mean())
