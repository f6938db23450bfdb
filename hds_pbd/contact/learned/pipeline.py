"""Training the learned monitor of a task from its demonstrations, tuning its hysteresis and
scoring it: what ``scripts/train_learned_monitor.py`` (the spindle's shipped weights) and
``hds-pbd task train-monitor`` (any built task's) both run.

:func:`train_monitor` makes the training set (synthetic samples over every formation of
the task's catalogue, and the demonstrations with a ``truth`` column, augmented and class
balanced: :class:`TrainingOptions`) and trains the net; :func:`choose_hysteresis` tunes
the hysteresis on validation demonstrations (:func:`tune`); :func:`score_monitor` and
:func:`score_labels` give a monitor's :class:`Figures` on recordings.
"""

from __future__ import annotations

import statistics
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from itertools import product
from pathlib import Path

import numpy as np

from hds_pbd.contact.formations import FormationCatalogue, load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.learned.monitor import LearnedMonitor, LearnedMonitorConfig
from hds_pbd.contact.learned.training import (
    LabelledSamples,
    recording_training_set,
    synthetic_training_set,
)
from hds_pbd.contact.monitor_api import ContactMonitor, run_monitor
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.metrics import accuracy, events, match_events, path_agrees, state_path
from hds_pbd.recording import Recording

__all__ = [
    "Figures",
    "HysteresisGrid",
    "TrainingOptions",
    "choose_hysteresis",
    "class_balanced",
    "score_labels",
    "score_monitor",
    "synthetic_accuracy",
    "train_monitor",
    "tune",
]


@dataclass
class Figures:
    """A monitor's figures on recordings with a ``truth`` column.

    Attributes
    ----------
    accuracy
        Mean over recordings of the per-sample accuracy with hysteresis.
    median_delay_ms
        Median event-detection delay over every detected true event, ms (NaN: none).
    true_events, missed, spurious
        Counts over all recordings (:func:`hds_pbd.metrics.match_events`, 0.5 s window).
    paths_equal
        Recordings whose recognised state path equals the truth path.
    recordings
        How many recordings.
    paths_agree
        Recordings whose recognised state path agrees with the truth's, its visits under
        25 ms optional (:func:`hds_pbd.metrics.path_agrees`).
    worst
        The lowest per-sample accuracy of a recording.
    """

    accuracy: float
    median_delay_ms: float
    true_events: int
    missed: int
    spurious: int
    paths_equal: int
    recordings: int
    paths_agree: int = 0
    worst: float = float("nan")

    def line(self) -> str:
        """One line of text."""
        return (
            f"accuracy {self.accuracy:.4f} (worst {self.worst:.4f})  median delay "
            f"{self.median_delay_ms:.0f} ms  missed {self.missed}/{self.true_events}  "
            f"spurious {self.spurious}  paths equal {self.paths_equal}/{self.recordings}, "
            f"agree (25 ms) {self.paths_agree}/{self.recordings}"
        )

    def to_dict(self) -> dict[str, float | int | None]:
        """The figures as JSON-ready numbers (NaN as ``None``)."""
        out: dict[str, float | int | None] = {}
        for key, value in vars(self).items():
            out[key] = None if isinstance(value, float) and np.isnan(value) else value
        return out


def score_labels(recordings: Sequence[Recording], labels: Sequence[Sequence[str]]) -> Figures:
    """:class:`Figures` of recognised label sequences, one per recording."""
    accs, delays, n_true, missed, spurious, equal, agree = [], [], 0, 0, 0, 0, 0
    for rec, lab in zip(recordings, labels):
        truth = list(rec.truth or ())
        accs.append(accuracy(truth, list(lab)))
        match = match_events(events(rec.times, truth), events(rec.times, list(lab)))
        delays += [d for d in match.delays_s if d is not None]
        n_true += len(match.true_events)
        missed += len(match.missed)
        spurious += len(match.spurious)
        equal += state_path(list(lab)) == state_path(truth)
        agree += path_agrees(truth, rec.times, state_path(list(lab)), brief_s=0.025)
    return Figures(
        accuracy=float(np.mean(accs)),
        median_delay_ms=1e3 * statistics.median(delays) if delays else float("nan"),
        true_events=n_true,
        missed=missed,
        spurious=spurious,
        paths_equal=equal,
        recordings=len(recordings),
        paths_agree=agree,
        worst=float(np.min(accs)),
    )


def score_monitor(
    make: Callable[[dict | None], ContactMonitor], recordings: Sequence[Recording]
) -> tuple[Figures, float]:
    """Figures of a monitor factory ``make(noise)`` on recordings, and its µs per sample.

    Each recording is read by a monitor told the noise its header declares, as a recording
    is read (:func:`~hds_pbd.contact.monitor_api.run_monitor`: each change at its onset).
    """
    labels, cost, samples = [], 0.0, 0
    cache: dict[str, ContactMonitor] = {}
    for rec in recordings:
        key = repr(rec.header.get("noise"))
        if key not in cache:
            cache[key] = make(rec.header.get("noise"))
        t0 = time.perf_counter()
        labels.append(run_monitor(cache[key], rec.times, rec.poses, rec.forces))
        cost += time.perf_counter() - t0
        samples += len(rec)
    return score_labels(recordings, labels), 1e6 * cost / max(samples, 1)


def tune(
    monitor: LearnedMonitor,
    recordings: Sequence[Recording],
    confirms: Sequence[int],
    margins: Sequence[float],
    neighbours: Sequence[bool],
    sure: Sequence[int] = (0,),
    sure_margins: Sequence[float] = (0.9,),
    max_delay_ms: float | None = None,
) -> tuple[LearnedMonitorConfig, list[tuple[LearnedMonitorConfig, Figures]]]:
    """The hysteresis setting with the best figures on ``recordings``, and every setting's.

    The grid is ``confirms`` x ``margins`` x ``neighbours`` x ``sure`` (a ``sure_confirm``
    not below ``confirm`` is skipped) x ``sure_margins``; the best has the most state
    paths agreeing with the truth, then the fewest spurious plus missed events, then the
    shortest median delay, then the highest accuracy; among those whose median delay is at
    most ``max_delay_ms`` when any is. The recordings are read as the loop's monitor reads
    its sensors, each change at the sample that confirmed it (``run_monitor(...,
    onset=False)``): the hysteresis is chosen for the loop, where its wait is a delay.
    ``monitor.config`` is left at the last setting tried;
    ``monitor.noise`` (what :meth:`LearnedMonitor.save` writes) is left as it was.
    """
    configs = [
        LearnedMonitorConfig(
            confirm=c, margin=m, neighbours_only=nb, sure_confirm=sc, sure_margin=sm
        )
        for c, m, nb, sc in product(confirms, margins, neighbours, sure)
        if sc < c
        for sm in (sure_margins if sc else sure_margins[:1])
    ]
    results = []
    for config in configs:
        monitor.config = config
        labels = [run_monitor(monitor, r.times, r.poses, r.forces, onset=False) for r in recordings]
        results.append((config, score_labels(recordings, labels)))
    quick = [r for r in results if max_delay_ms is None or r[1].median_delay_ms <= max_delay_ms]
    best = max(
        quick or results,
        key=lambda cf: (
            cf[1].paths_agree,
            -(cf[1].missed + cf[1].spurious),
            -cf[1].median_delay_ms,
            cf[1].accuracy,
        ),
    )
    return best[0], results


@dataclass(frozen=True)
class HysteresisGrid:
    """The hysteresis settings :func:`choose_hysteresis` tries (see :func:`tune`).

    Attributes
    ----------
    confirm, margin, neighbours_only, sure_confirm, sure_margin
        The values of each :class:`LearnedMonitorConfig` field tried.
    max_delay_ms
        Tune among the settings with at most this median delay, ms (when any has).
    """

    confirm: tuple[int, ...] = (2, 3, 4)
    margin: tuple[float, ...] = (0.0, 0.3, 0.6)
    neighbours_only: tuple[bool, ...] = (False, True)
    sure_confirm: tuple[int, ...] = (0, 2)
    sure_margin: tuple[float, ...] = (0.9,)
    max_delay_ms: float | None = None

    @property
    def size(self) -> int:
        """The number of combinations of the grid (before skipping)."""
        return (
            len(self.confirm)
            * len(self.margin)
            * len(self.neighbours_only)
            * len(self.sure_confirm)
        )


def choose_hysteresis(
    monitor: LearnedMonitor,
    validation: Sequence[Recording],
    grid: HysteresisGrid = HysteresisGrid(),
    progress: Callable[[str], None] | None = None,
) -> LearnedMonitorConfig:
    """Set ``monitor.config`` to the best setting of ``grid`` on ``validation`` and return it.

    With no validation recordings or a grid of one setting, no tuning: the first of each
    field (a ``sure_confirm`` not below ``confirm`` is off). ``progress`` gets one line
    per setting tried.
    """
    if validation and grid.size > 1:
        best, results = tune(
            monitor,
            validation,
            grid.confirm,
            grid.margin,
            grid.neighbours_only,
            grid.sure_confirm,
            sure_margins=grid.sure_margin,
            max_delay_ms=grid.max_delay_ms,
        )
        for config, fig in results:
            if progress:
                progress(
                    f"  confirm {config.confirm} margin {config.margin:.2f} "
                    f"neighbours_only {int(config.neighbours_only)} "
                    f"sure_confirm {config.sure_confirm} "
                    f"sure_margin {config.sure_margin:.2f}: {fig.line()}"
                )
    else:
        best = LearnedMonitorConfig(
            confirm=grid.confirm[0],
            margin=grid.margin[0],
            neighbours_only=grid.neighbours_only[0],
            sure_confirm=grid.sure_confirm[0] if grid.sure_confirm[0] < grid.confirm[0] else 0,
            sure_margin=grid.sure_margin[0],
        )
    monitor.config = best
    return best


def class_balanced(samples: LabelledSamples, power: float) -> LabelledSamples:
    """``samples`` with rare formations weighing more: weight ∝ frequency^-power, mean 1."""
    counts = Counter(samples.labels)
    weights = np.array([counts[label] for label in samples.labels], dtype=float)
    weights = (weights / weights.mean()) ** -power
    return replace(samples, weights=weights / weights.mean())


@dataclass(frozen=True)
class TrainingOptions:
    """How :func:`train_monitor` makes its training set and trains the net.

    Attributes
    ----------
    poses_per_formation, draws_per_pose
        Synthetic samples (:func:`synthetic_training_set`).
    synthetic_weight
        Weight of each synthetic sample in the loss.
    draws
        Copies of each training demonstration (the first as recorded;
        :func:`recording_training_set`).
    offset, offset_fraction
        The copies' support calibration offsets: the largest, m, and how often.
    force_jitter
        Extra force noise of the copies, N.
    class_balance
        Rare formations of the demonstrations weigh more: weight ∝ frequency^-power
        (:func:`class_balanced`); 0 for none.
    context, context_alpha
        The temporal context features and their reference (:class:`LearnedMonitor`).
    epochs, hidden
        Passes over the data and hidden layer widths (:func:`train_mlp`).
    seed
        Seeds the training data and the weights.
    """

    poses_per_formation: int = 120
    draws_per_pose: int = 4
    synthetic_weight: float = 1.0
    draws: int = 3
    offset: float = 2e-3
    offset_fraction: float = 0.5
    force_jitter: float = 0.1
    class_balance: float = 0.3
    context: bool = True
    context_alpha: float = 1.0
    epochs: int = 30
    hidden: tuple[int, ...] = field(default=(192, 128))
    seed: int = 0


def _recording_name(rec: Recording) -> str:
    """A recording's file name, or for one never written its sketch and seed."""
    if rec.source:
        return Path(rec.source).name
    return f"{rec.header.get('strategy', 'recording')} seed={rec.header.get('seed')}"


def train_monitor(
    training: Sequence[Recording],
    options: TrainingOptions = TrainingOptions(),
    *,
    catalogue: FormationCatalogue | None = None,
    geometry: TaskGeometry | None = None,
    noise: NoiseModel | None = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[LearnedMonitor, int]:
    """Train a learned monitor on synthetic samples and demonstrations (hysteresis untuned).

    Parameters
    ----------
    training
        Demonstrations with a ``truth`` column, of the task of ``geometry``.
    options
        The training set's sizes and augmentation, and the net's.
    catalogue, geometry
        The task's formations and geometry (default: the bundled spindle's).
    noise
        The sensor noise of the synthetic samples and the features' scale (default: the
        loop's, :class:`NoiseModel`'s default).
    progress
        Called with a line now and then (the set's size, every few epochs).

    Returns
    -------
    monitor
        The :class:`LearnedMonitor`; its ``sources`` name the synthetic set and every
        recording with its options.
    samples
        The number of training samples (synthetic and recorded, every copy).
    """
    say = progress or (lambda _line: None)
    t0 = time.perf_counter()
    cat = catalogue or load_spindle_catalogue()
    o = options
    parts = [
        synthetic_training_set(
            cat,
            geometry=geometry,
            noise=noise,
            poses_per_formation=o.poses_per_formation,
            draws_per_pose=o.draws_per_pose,
            seed=o.seed,
            context_alpha=o.context_alpha,
        ).reweighted(o.synthetic_weight)
    ]
    if training:
        recorded = recording_training_set(
            training,
            draws=o.draws,
            offset=o.offset,
            offset_fraction=o.offset_fraction,
            force_jitter=o.force_jitter,
            seed=o.seed,
            context_alpha=o.context_alpha,
        )
        parts.append(class_balanced(recorded, o.class_balance))
    train = LabelledSamples.concatenate(parts)
    say(
        f"training samples {len(train)} ({len(training)} recordings x {o.draws}), made in "
        f"{time.perf_counter() - t0:.1f} s"
    )
    ids = [f.id for f in cat.formations]
    unseen = [fid for fid in ids if fid not in set(train.labels)]
    say(
        f"formations with training samples: {len(ids) - len(unseen)} of {len(ids)}"
        + (f" (none for {', '.join(unseen)})" if unseen else "")
    )
    t1 = time.perf_counter()
    sources = [
        f"synthetic seed={o.seed} poses_per_formation={o.poses_per_formation} "
        f"draws_per_pose={o.draws_per_pose} weight={o.synthetic_weight}",
        *(
            f"recording {_recording_name(r)} draws={o.draws} "
            f"offset={o.offset} offset_fraction={o.offset_fraction} "
            f"force_jitter={o.force_jitter} class_balance={o.class_balance}"
            for r in training
        ),
    ]
    monitor = LearnedMonitor.train(
        train,
        cat,
        noise=noise,
        geometry=geometry,
        hidden=tuple(o.hidden),
        epochs=o.epochs,
        seed=o.seed,
        sources=sources,
        context=o.context,
        context_alpha=o.context_alpha,
        progress=progress,
    )
    say(f"trained in {time.perf_counter() - t1:.1f} s, {monitor.net.n_parameters} parameters")
    return monitor, len(train)


def synthetic_accuracy(
    monitor: LearnedMonitor,
    *,
    poses_per_formation: int = 20,
    seed: int = 1000,
    noise: NoiseModel | None = None,
) -> tuple[float, int]:
    """The per-sample accuracy (no hysteresis) of ``monitor`` on fresh synthetic samples of
    its catalogue and geometry (two draws per pose, sensor ``noise``: default the loop's),
    and how many samples; use a ``seed`` the training did not."""
    held = synthetic_training_set(
        monitor.catalogue,
        geometry=monitor.geometry,
        noise=noise,
        poses_per_formation=poses_per_formation,
        draws_per_pose=2,
        seed=seed,
    )
    truth = np.array(held.labels)
    acc = float(np.mean(np.array(monitor.predict(held.poses, held.forces)) == truth))
    return acc, len(held)
