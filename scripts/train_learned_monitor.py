"""Train the learned Process Monitor and write the shipped weights.

Usage::

    .venv/bin/python scripts/train_learned_monitor.py --demos DIR [--validation-demos DIR]
        [--held-out DIR] [--out PATH] [--tune-only WEIGHTS] [options]

The shipped ``hds_pbd/data/spindle/learned_monitor.npz`` (every sample read on its own,
its temporal context against an exponential average of the samples before, about 25 ms
at 200 Hz) was made by::

    python scripts/bench_demonstrations.py -n 60 --seed0 2000 --jobs 1 --out build/train60
    python scripts/bench_demonstrations.py -n 60 --seed0 2100 --jobs 1 --out build/train2100
    python scripts/train_learned_monitor.py --demos build/train60 \
        --validation-demos build/train2100 --context-alpha 0.2 --out build/expD.npz \
        --tune-confirm 2 3 4 --tune-margin 0.3 0.6 0.8 --tune-neighbours 0 \
        --tune-sure 0 2 --tune-sure-margin 0.75 0.9
    python scripts/train_learned_monitor.py --demos build/train60 \
        --validation-demos build/train2100 --tune-only build/expD.npz \
        --tune-confirm 3 --tune-margin 0.6 --tune-neighbours 0 --tune-sure 0 \
        --tune-sure-margin 0.75 --out hds_pbd/data/spindle/learned_monitor.npz

The tuning picked confirm 2, margin 0.8. The second step sets the hysteresis to
confirm 3, margin 0.6, with no sure wins: a single setting, so no tuning. That setting
read the design demonstrations (seeds 9000-9049 and 9500-9549) about as well (mean 0.992
against 0.990), and with confirm 2 the closed loop thrashed (``docs/results/monitor.md``).
The simulations take about 10-20 s of wall each on one core, the training about 9 minutes
on a shared core (most of it the 30 epochs), the re-tuning a few minutes.

Trains the multilayer perceptron of :mod:`hds_pbd.contact.learned` (with
:mod:`hds_pbd.contact.learned.pipeline`, which ``hds-pbd task train-monitor`` runs for any
built task) on

- synthetic labelled samples spread over every contact formation of the spindle task
  (``--poses-per-formation``, ``--draws-per-pose``), so that every formation has samples;
- simulated demonstrations with a ``truth`` column (``--demos DIR``: every
  ``demo*.csv`` there, made by ``scripts/bench_demonstrations.py --out DIR``; the
  shipped weights used seeds 2000-2059, see above). Every
  ``--validation-every``-th demonstration (by file order) is held out of training and
  used to tune the hysteresis; the others enter ``--draws`` times: as recorded, then with
  fresh pose noise from the recorded true pose, extra force noise (``--force-jitter``)
  and, with probability ``--offset-fraction``, a support calibration offset of up to
  ``--offset`` m in x and y (labels unchanged). Rare formations weigh more with
  ``--class-balance`` (sample weight ∝ frequency^-power among the recorded samples);
- optionally recordings given with ``--recording`` (the package's demo*.csv are not used
  by default, so that they stay held out).

After training, the hysteresis (``confirm``, ``margin``, ``neighbours_only``,
``sure_confirm``; see :class:`hds_pbd.contact.learned.LearnedMonitorConfig`) is chosen on
the validation demonstrations from the grid ``--tune-confirm`` x ``--tune-margin`` x
``--tune-neighbours`` x ``--tune-sure`` (a ``sure_confirm`` not below ``confirm`` is
skipped): the setting with the most state paths equal to the truth, then the fewest
spurious plus missed events, then the shortest median delay, then the highest accuracy
(one setting: no tuning); with ``--tune-max-delay-ms D``, among the settings whose median
delay is at most D ms, when any is.
The weights are written as ``.npz`` (default ``hds_pbd/data/spindle/learned_monitor.npz``)
and reloaded; the script prints the per-sample accuracy on held-out synthetic samples
(``--held-out-seed``), the validation figures and, for each ``--held-out`` directory
(never trained or tuned on), the learned and the geometric monitor's figures: per-sample
accuracy with hysteresis, median event-detection delay, missed and spurious events
(:func:`hds_pbd.metrics.match_events`), state paths equal to the truth and compute per
sample. Deterministic for given data and ``--seed``. ``--tune-only WEIGHTS`` skips the
training and re-tunes the hysteresis of saved weights on the validation demonstrations
(the net is kept as it is).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hds_pbd.contact.learned import LearnedMonitor, default_weights_path, load_learned_monitor
from hds_pbd.contact.learned.pipeline import (
    HysteresisGrid,
    TrainingOptions,
    choose_hysteresis,
    score_monitor,
    synthetic_accuracy,
    train_monitor,
)
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.recording import Recording, load_recording


def recordings_in(directory: str | Path) -> list[Recording]:
    """Every ``demo*.csv`` recording in ``directory``, in name order."""
    paths = sorted(Path(directory).glob("demo*.csv"))
    if not paths:
        raise SystemExit(f"{directory}: no demo_*.csv recordings (see the usage above)")
    return [load_recording(p) for p in paths]


def main(argv: list[str] | None = None) -> int:
    """Train, tune, save, reload and score; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out",
        default="build/learned_monitor.npz",
        help=f"weights file (.npz); {default_weights_path()} replaces the shipped ones",
    )
    ap.add_argument("--demos", action="append", default=[], help="directory of demo*.csv")
    ap.add_argument("--validation-every", type=int, default=5, help="every k-th demo validates")
    ap.add_argument("--recording", action="append", default=[], help="another training CSV")
    ap.add_argument("--held-out", action="append", default=[], help="directory to report on")
    ap.add_argument("--poses-per-formation", type=int, default=120)
    ap.add_argument("--draws-per-pose", type=int, default=4)
    ap.add_argument("--synthetic-weight", type=float, default=1.0, help="weight of each")
    ap.add_argument("--draws", type=int, default=3, help="copies of each training demo")
    ap.add_argument("--offset", type=float, default=2e-3, help="largest calibration offset, m")
    ap.add_argument("--offset-fraction", type=float, default=0.5)
    ap.add_argument("--force-jitter", type=float, default=0.1, help="extra force noise, N")
    ap.add_argument("--class-balance", type=float, default=0.3, help="power, 0 for none")
    ap.add_argument("--no-context", action="store_true", help="no temporal context features")
    ap.add_argument(
        "--context-alpha",
        type=float,
        default=1.0,
        help="temporal context against an exponential average of the samples before, of "
        "this weight (1: the previous sample)",
    )
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--hidden", type=int, nargs="+", default=[192, 128])
    ap.add_argument("--seed", type=int, default=0, help="training data and weights seed")
    ap.add_argument("--tune-confirm", type=int, nargs="+", default=[2, 3, 4])
    ap.add_argument("--tune-margin", type=float, nargs="+", default=[0.0, 0.3, 0.6])
    ap.add_argument("--tune-neighbours", type=int, nargs="+", default=[0, 1], help="0/1")
    ap.add_argument("--tune-sure", type=int, nargs="+", default=[0, 2], help="0: off")
    ap.add_argument("--tune-sure-margin", type=float, nargs="+", default=[0.9])
    ap.add_argument(
        "--validation-demos",
        action="append",
        default=[],
        help="directory of demo*.csv used only to tune the hysteresis",
    )
    ap.add_argument(
        "--tune-only",
        metavar="WEIGHTS",
        help="no training: re-tune the hysteresis of these weights on the validation demos",
    )
    ap.add_argument(
        "--tune-max-delay-ms",
        type=float,
        help="tune among the settings with at most this median delay (when any has)",
    )
    ap.add_argument("--held-out-seed", type=int, default=1000)
    ap.add_argument("--held-out-poses", type=int, default=20, help="held-out poses per formation")
    args = ap.parse_args(argv)

    demos = [r for d in args.demos for r in recordings_in(d)]
    k = max(1, args.validation_every)
    validation = [r for i, r in enumerate(demos) if k > 1 and i % k == k - 1]
    validation += [r for d in args.validation_demos for r in recordings_in(d)]
    training = [r for i, r in enumerate(demos) if not (k > 1 and i % k == k - 1)]
    training += [load_recording(p) for p in args.recording]
    if args.tune_only:
        monitor = load_learned_monitor(path=args.tune_only)
        print(f"re-tuning {args.tune_only} on {len(validation)} validation recordings")
    else:
        monitor = _train(args, training, validation)
    _tune_save_report(args, monitor, validation)
    return 0


def _train(
    args: argparse.Namespace,
    training: list[Recording],
    validation: list[Recording],
) -> LearnedMonitor:
    """Make the training set and train the net (hysteresis not yet tuned)."""
    options = TrainingOptions(
        poses_per_formation=args.poses_per_formation,
        draws_per_pose=args.draws_per_pose,
        synthetic_weight=args.synthetic_weight,
        draws=args.draws,
        offset=args.offset,
        offset_fraction=args.offset_fraction,
        force_jitter=args.force_jitter,
        class_balance=args.class_balance,
        context=not args.no_context,
        context_alpha=args.context_alpha,
        epochs=args.epochs,
        hidden=tuple(args.hidden),
        seed=args.seed,
    )
    print(f"validation recordings {len(validation)}")
    monitor, _ = train_monitor(training, options, progress=print)
    return monitor


def _tune_save_report(
    args: argparse.Namespace, monitor: LearnedMonitor, validation: list[Recording]
) -> None:
    """Tune the hysteresis on ``validation``, save, reload and print the figures."""
    grid = HysteresisGrid(
        confirm=tuple(args.tune_confirm),
        margin=tuple(args.tune_margin),
        neighbours_only=tuple(bool(v) for v in args.tune_neighbours),
        sure_confirm=tuple(args.tune_sure),
        sure_margin=tuple(args.tune_sure_margin),
        max_delay_ms=args.tune_max_delay_ms,
    )
    best = choose_hysteresis(monitor, validation, grid, progress=print)
    print(f"hysteresis: {best}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    monitor.save(out)
    reloaded = load_learned_monitor(path=out)
    acc, n_held = synthetic_accuracy(
        reloaded, poses_per_formation=args.held_out_poses, seed=args.held_out_seed
    )
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")
    print(f"accuracy: held-out synthetic {acc:.4f} ({n_held} samples, no hysteresis)")
    if validation:
        fig, _ = score_monitor(lambda noise: load_learned_monitor(noise, path=out), validation)
        print(f"validation ({len(validation)} recordings): {fig.line()}")
    for directory in args.held_out:
        recs = recordings_in(directory)
        for name, make in (
            ("learned", lambda noise: load_learned_monitor(noise, path=out)),
            ("geometric", lambda noise: make_monitor("geometric", noise)),
        ):
            fig, us = score_monitor(make, recs)
            print(f"held-out {directory} {name}: {fig.line()}  {us:.0f} us/sample")


if __name__ == "__main__":
    sys.exit(main())
