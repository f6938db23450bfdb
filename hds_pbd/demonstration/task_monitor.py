"""A built task's own learned Process Monitor, trained on its simulated demonstrations.

:func:`train_task_monitor` (``hds-pbd task train-monitor DIR``) plays every sketch the task
ships (:func:`task_sketches`) with several seeds each, the person's seeded variation as
:func:`hds_pbd.demonstrator.demonstrate` applies it (speed, wiggles, hesitations, a
back-off and retry), keeps the last quarter of each sketch's seeds to tune the hysteresis
and to score, trains the learned monitor on the task's geometry and catalogue with the
training code the spindle's shipped weights came from
(:mod:`hds_pbd.contact.learned.pipeline`), and writes into the task directory:

=========================  ===============================================================
file                       what
=========================  ===============================================================
monitor/weights.npz        the weights (:meth:`~hds_pbd.contact.learned.LearnedMonitor.save`)
monitor/training.json      what they were trained on: the SHA-256 of the model and of
                           ``formations.json`` (a directory built again needs training
                           again: :func:`~hds_pbd.contact.task_contact.monitor_kind`), the
                           sketches,
                           the seeds (training and validation), the counts, the options,
                           the hysteresis chosen, the validation figures of the learned
                           and the geometric monitor, the held-out synthetic accuracy
=========================  ===============================================================

The same directory, sketches and options give the same weights.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hds_pbd import __version__
from hds_pbd.contact.learned import LearnedMonitor, load_learned_monitor
from hds_pbd.contact.learned.pipeline import (
    Figures,
    HysteresisGrid,
    TrainingOptions,
    choose_hysteresis,
    score_monitor,
    synthetic_accuracy,
    train_monitor,
)
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.contact.noise import NoiseModel
from hds_pbd.contact.task_build import read_task_directory
from hds_pbd.contact.task_contact import (
    TASK_MONITOR_RECORD,
    TaskContact,
    formations_sha256,
    load_task_contact,
    task_monitor_weights,
)
from hds_pbd.demonstration.waypoints import load_waypoints, shipped_sketch_paths
from hds_pbd.errors import InputError
from hds_pbd.recording import Recording
from hds_pbd.safeio import atomic_path, write_text_atomic

__all__ = [
    "DEFAULT_EPOCHS",
    "DEFAULT_SEEDS",
    "TaskMonitorTraining",
    "simulate_sketches",
    "task_sketches",
    "train_task_monitor",
]

DEFAULT_SEEDS = 8
"""Seeds per sketch (``--seeds``): 6 train the net and 2 tune the hysteresis and score."""

DEFAULT_EPOCHS = 20
"""Passes over the training set (``--epochs``)."""

TRAINING_FORMAT = 1
"""The format of ``monitor/training.json``."""


def task_sketches(directory: str | Path) -> list[Path]:
    """The sketches a built task ships: ``demonstrations/*.yaml`` beside the model file it
    was built from (``build.json``'s ``model``), else the package's
    ``models/<task>/demonstrations/`` (:func:`shipped_sketch_paths`); those of its task
    only, by name.

    Raises
    ------
    InputError
        As :func:`~hds_pbd.contact.task_build.read_task_directory`, and when no sketch of
        the task is found (naming where it looked).
    """
    found = read_task_directory(directory)
    name = load_task_contact(directory).geometry.task.name
    beside = Path(found.source).parent / "demonstrations" if found.source else None
    paths = sorted(beside.glob("*.yaml")) if beside is not None and beside.is_dir() else []
    if not paths:
        paths = shipped_sketch_paths(name)
    keep = [p for p in paths if load_waypoints(p).task == name]
    if not keep:
        where = f"{beside} nor " if beside is not None else ""
        raise InputError(
            f"no sketch of the {name} task in {where}the package's models/{name}/"
            "demonstrations/: give the sketches (--sketch W.yaml)",
            source=str(Path(directory) / "build.json"),
            field="model",
            value=found.source,
        )
    return keep


def _simulate_one(job: tuple[str, str, int]) -> Recording:
    """One demonstration of a task directory: (directory, sketch file, seed)."""
    from hds_pbd.demonstrator import demonstrate

    directory, sketch, seed = job
    return demonstrate(None, seed, waypoints=sketch, task=directory)


def simulate_sketches(
    directory: str | Path,
    sketches: Sequence[str | Path],
    seeds: Sequence[int],
    *,
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
) -> list[list[Recording]]:
    """Simulate every sketch with every seed on a task directory.

    Parameters
    ----------
    directory
        The task directory (``hds-pbd task build``).
    sketches
        Sketch files of its task.
    seeds
        The demonstrations' seeds (style and sensor noise), the same for every sketch.
    jobs
        Processes (1: in this one).
    progress
        Called with a line per demonstration done.

    Returns
    -------
    list of list of Recording
        Per sketch, per seed, in the given orders.
    """
    work = [(str(directory), str(s), int(seed)) for s in sketches for seed in seeds]
    out: list[Recording] = []

    def report(rec: Recording) -> None:
        out.append(rec)
        if progress:
            h = rec.header
            progress(
                f"[{len(out)}/{len(work)}] {h.get('strategy')} seed {h.get('seed')}: "
                f"{rec.times[-1]:.1f} s simulated in {h.get('wall_s')} s, seated "
                f"{'yes' if h.get('seated') else 'no'}"
            )

    if jobs <= 1:
        for job in work:
            report(_simulate_one(job))
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            for rec in pool.map(_simulate_one, work):
                report(rec)
    n = len(seeds)
    return [out[k * n : (k + 1) * n] for k in range(len(sketches))]


@dataclass(frozen=True)
class TaskMonitorTraining:
    """What :func:`train_task_monitor` wrote.

    Attributes
    ----------
    weights, record
        ``DIR/monitor/weights.npz`` and ``DIR/monitor/training.json``.
    summary
        The record's content (see the module).
    """

    weights: Path
    record: Path
    summary: dict[str, Any]

    def text(self) -> str:
        """A few lines: the counts, the validation figures, the files."""
        s = self.summary
        learned, geometric = s["validation"]["learned"], s["validation"]["geometric"]
        lines = [
            f"{s['task']}: {len(s['sketches'])} sketches x {len(s['seeds']['training'])} "
            f"training seeds ({s['counts']['training_recordings']} demonstrations, "
            f"{s['counts']['training_samples']} samples with the synthetic ones), "
            f"{s['epochs']} epochs",
        ]
        if learned is not None:
            lines.append(
                f"validation ({s['counts']['validation_recordings']} demonstrations, seeds "
                f"{', '.join(map(str, s['seeds']['validation']))}): per-sample accuracy "
                f"learned {learned['accuracy']:.4f}, geometric {geometric['accuracy']:.4f}"
            )
        lines.append(f"held-out synthetic accuracy {s['held_out_synthetic']['accuracy']:.4f}")
        lines.append(f"wrote {self.weights} and {self.record}")
        return "\n".join(lines)


def train_task_monitor(
    directory: str | Path,
    *,
    seeds: int = DEFAULT_SEEDS,
    seed0: int = 0,
    epochs: int = DEFAULT_EPOCHS,
    jobs: int = 2,
    sketches: Sequence[str | Path] | None = None,
    options: TrainingOptions | None = None,
    grid: HysteresisGrid | None = None,
    progress: Callable[[str], None] | None = None,
) -> TaskMonitorTraining:
    """Train a built task's learned monitor on its simulated demonstrations and write it.

    Parameters
    ----------
    directory
        The task directory (``hds-pbd task build``); the weights go to its ``monitor/``.
    seeds
        Demonstrations per sketch, seeds ``seed0 .. seed0 + seeds - 1``; the last quarter
        of them (at least one from 2 seeds on) tune the hysteresis and give the validation
        figures, the others train the net.
    seed0
        The first seed.
    epochs
        Passes over the training set.
    jobs
        Processes simulating the demonstrations.
    sketches
        The sketch files (default: :func:`task_sketches`).
    options
        The training set's sizes and the net's (default: :class:`TrainingOptions`, the
        spindle's, with ``epochs``); ``epochs`` overrides its own.
    grid
        The hysteresis settings tried (default: :class:`HysteresisGrid`'s).
    progress
        Called with a status line now and then (each demonstration, the training, the
        tuning).

    Returns
    -------
    TaskMonitorTraining
        The files written and what they hold.

    Raises
    ------
    InputError
        On a directory that is no built task, a sketch that does not load or is of
        another task, no sketch found, or ``seeds`` or ``epochs`` below 1.
    """
    say = progress or (lambda _line: None)
    if seeds < 1:
        raise InputError("must be at least 1", field="seeds", value=seeds)
    if epochs < 1:
        raise InputError("must be at least 1", field="epochs", value=epochs)
    t0 = time.perf_counter()
    contact = load_task_contact(directory)
    found = read_task_directory(directory)
    g = contact.geometry
    paths = [Path(p) for p in sketches] if sketches else task_sketches(directory)
    names = [load_waypoints(p).strategy for p in paths]
    all_seeds = [seed0 + k for k in range(seeds)]
    n_val = max(1, seeds // 4) if seeds >= 2 else 0
    train_seeds, val_seeds = all_seeds[: seeds - n_val], all_seeds[seeds - n_val :]
    say(
        f"{g.task.name}: {len(paths)} sketches ({', '.join(names)}) x {seeds} seeds "
        f"({seed0}-{seed0 + seeds - 1}; validation {val_seeds or 'none'}), {jobs} processes"
    )
    recs = simulate_sketches(directory, paths, all_seeds, jobs=jobs, progress=say)
    training = [r for per in recs for r in per[: len(train_seeds)]]
    validation = [r for per in recs for r in per[len(train_seeds) :]]
    sensors = g.task.sensors
    noise = NoiseModel(pose_std=tuple(sensors.pose_std), force_std=sensors.force_std)  # type: ignore[arg-type]
    base = options or TrainingOptions()
    opts = TrainingOptions(**{**asdict(base), "epochs": int(epochs)})
    monitor, n_samples = train_monitor(
        training, opts, catalogue=contact.catalogue, geometry=g, noise=noise, progress=say
    )
    say(f"tuning the hysteresis on {len(validation)} validation demonstrations")
    best = choose_hysteresis(monitor, validation, grid or HysteresisGrid())
    say(f"hysteresis: {best}")
    weights = task_monitor_weights(directory)
    weights.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(weights) as tmp:
        monitor.save(tmp)
    reloaded = _reload(weights, contact)
    figures: dict[str, Figures | None] = {"learned": None, "geometric": None}
    if validation:
        figures["learned"], _ = score_monitor(lambda n: _reload(weights, contact, n), validation)
        figures["geometric"], _ = score_monitor(
            lambda n: make_monitor(
                "geometric", n, geometry=contact.geometry, catalogue=contact.catalogue
            ),
            validation,
        )
    acc, n_held = synthetic_accuracy(reloaded, seed=opts.seed + 1000, noise=noise)
    counts = {
        "training_recordings": len(training),
        "validation_recordings": len(validation),
        "training_recording_samples": sum(len(r) for r in training),
        "training_samples": n_samples,
        "formations": len(contact.catalogue.formations),
        "features": monitor.features.size,
        "parameters": monitor.net.n_parameters,
    }
    summary: dict[str, Any] = {
        "format": TRAINING_FORMAT,
        "task": g.task.name,
        "model_sha256": hashlib.sha256(Path(found.model).read_bytes()).hexdigest(),
        "formations_sha256": formations_sha256(directory),
        "weights": f"{weights.parent.name}/{weights.name}",
        "sketches": [
            {"strategy": s, "file": str(p), "sha256": hashlib.sha256(p.read_bytes()).hexdigest()}
            for s, p in zip(names, paths)
        ],
        "seeds": {"training": train_seeds, "validation": val_seeds},
        "epochs": int(epochs),
        "options": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(opts).items()},
        "noise": {"pose_std": list(noise.pose_std), "force_std": noise.force_std},
        "hysteresis": asdict(best),
        "counts": counts,
        "validation": {k: None if v is None else v.to_dict() for k, v in figures.items()},
        "held_out_synthetic": {
            "accuracy": acc,
            "samples": n_held,
            "seed": opts.seed + 1000,
            "hysteresis": False,
        },
        "seconds": round(time.perf_counter() - t0, 1),
        "hds_pbd": __version__,
    }
    record = weights.parent / TASK_MONITOR_RECORD
    write_text_atomic(record, json.dumps(summary, indent=1) + "\n")
    return TaskMonitorTraining(weights=weights, record=record, summary=summary)


def _reload(
    weights: Path, contact: TaskContact, noise: dict[str, Any] | None = None
) -> LearnedMonitor:
    """The written weights, read back as ``hds-pbd monitor --task DIR`` reads them."""
    return load_learned_monitor(
        noise, path=weights, geometry=contact.geometry, catalogue=contact.catalogue
    )
