"""``hds-pbd task``: build a task directory from a task model file.

``hds-pbd task build MODEL.yaml --out DIR [--seed N] [--seeds N] [--neighbour-events]``
enumerates the task's contact formations and writes into ``DIR`` the formation catalogue
(``formations.json``), the planner's task (``task.yaml``), the contact sheet
(``formations.png``), a copy of the model, the plant's SDFormat models (``models/``) and
``build.json`` (the model's path and SHA-256, the seed, the counts); see
:mod:`hds_pbd.contact.task_build`. The same seed gives
the same files. Progress (how the formation count grows as the sampling goes on) goes to
stderr, the summary to stdout.

``hds-pbd task train-monitor DIR [--seeds N] [--seed0 S] [--epochs E] [--jobs J]
[--sketch W.yaml ...]`` simulates the task's own demonstrations (every sketch it ships,
``--seeds`` seeds each), trains its learned monitor on its geometry and catalogue and
writes ``DIR/monitor/weights.npz`` and ``DIR/monitor/training.json``
(:mod:`hds_pbd.demonstration.task_monitor`); ``hds-pbd monitor`` and ``learn`` with
``--task DIR --monitor learned`` then read it. Progress (each
demonstration, the training's epochs, the tuning) goes to stderr, the summary to stdout.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from hds_pbd.cli.options import seed_number
from hds_pbd.contact.task_build import DEFAULT_SEEDS, build_task
from hds_pbd.limits import (
    MAX_EPOCHS,
    MAX_SEEDS_PER_PRIMITIVE,
    MAX_SEEDS_PER_SKETCH,
    MAX_WORKERS,
    check_count,
)
from hds_pbd.safeio import check_output_dir

__all__ = ["add_task_parser"]


def add_task_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``hds-pbd task build MODEL.yaml --out DIR [--seed N] [--seeds N]`` and
    ``hds-pbd task train-monitor DIR [--seeds N] [--seed0 S] [--epochs E] [--jobs J]``.

    Parameters
    ----------
    subparsers
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``task`` subparser (its own subcommands: ``build``, ``train-monitor``).
    """
    p = subparsers.add_parser(
        "task",
        help="build a task directory from a task model file",
        description="Work on a task model file (docs/task_model.md).",
    )
    actions = p.add_subparsers(
        dest="task_command",
        metavar="ACTION",
        parser_class=type(p),
        help="what to do: build, train-monitor",
    )
    actions.required = True
    b = actions.add_parser(
        "build",
        help="formations, planner task and contact sheet of a task model",
        description="Enumerate the contact formations of a task model and write the task "
        "directory: formations.json, task.yaml, formations.png, the model's copy, the "
        "plant's SDF models (models/) and build.json. The same seed gives the same files.",
    )
    b.add_argument("model", metavar="MODEL.yaml", help="the task model file")
    b.add_argument(
        "--out", required=True, metavar="DIR", help="the task directory (created; files replaced)"
    )
    b.add_argument("--seed", default="0", help="random seed of the enumeration (default: 0)")
    b.add_argument(
        "--seeds",
        default=str(DEFAULT_SEEDS),
        metavar="N",
        help=f"seed poses per primitive: more finds more of the rarer formations, slower "
        f"(default: {DEFAULT_SEEDS})",
    )
    b.add_argument(
        "--neighbour-events",
        action="store_true",
        help="also an event between every two formations one primitive apart",
    )
    b.set_defaults(run=_run_build)
    _add_train_monitor(actions)
    return p


def _add_train_monitor(actions: Any) -> None:
    from hds_pbd.demonstration.task_monitor import DEFAULT_EPOCHS
    from hds_pbd.demonstration.task_monitor import DEFAULT_SEEDS as TRAIN_SEEDS

    t = actions.add_parser(
        "train-monitor",
        help="train a built task's learned monitor on its simulated demonstrations",
        description="Simulate the task's demonstrations (every sketch it ships, several "
        "seeds each, with the person's seeded variation), train the learned Process "
        "Monitor on its geometry and catalogue, and write DIR/monitor/weights.npz and "
        "DIR/monitor/training.json (what it was trained on, the validation figures). The "
        "last quarter of each sketch's seeds tune the hysteresis and are scored. Then "
        "hds-pbd monitor/learn --task DIR --monitor learned read it.",
    )
    t.add_argument("directory", metavar="DIR", help="the task directory (hds-pbd task build)")
    t.add_argument(
        "--seeds",
        default=str(TRAIN_SEEDS),
        metavar="N",
        help=f"demonstrations per sketch (default: {TRAIN_SEEDS}; the last quarter, at least "
        "one from 2 on, validate)",
    )
    t.add_argument("--seed0", default="0", metavar="S", help="the first seed (default: 0)")
    t.add_argument(
        "--epochs",
        default=str(DEFAULT_EPOCHS),
        metavar="E",
        help=f"passes over the training set (default: {DEFAULT_EPOCHS})",
    )
    t.add_argument("--jobs", default="2", metavar="J", help="processes simulating (default: 2)")
    t.add_argument(
        "--sketch",
        action="append",
        default=[],
        metavar="W.yaml",
        help="a sketch to demonstrate, repeatable (default: every sketch the task ships: "
        "demonstrations/ beside its model file, else models/<task>/demonstrations/)",
    )
    t.add_argument("--quiet", action="store_true", help="no progress on stderr")
    t.set_defaults(run=_run_train_monitor)


def _run_train_monitor(args: argparse.Namespace) -> str:
    from hds_pbd.demonstration.task_monitor import train_task_monitor

    seeds = check_count(args.seeds, "--seeds", 1, MAX_SEEDS_PER_SKETCH)
    seed0 = seed_number(args.seed0, "--seed0")
    epochs = check_count(args.epochs, "--epochs", 1, MAX_EPOCHS)
    jobs = check_count(args.jobs, "--jobs", 1, MAX_WORKERS)
    seed_number(str(seed0 + seeds - 1), "--seed0 + --seeds - 1")  # the last seed, in range
    result = train_task_monitor(
        args.directory,
        seeds=seeds,
        seed0=seed0,
        epochs=epochs,
        jobs=jobs,
        sketches=args.sketch or None,
        progress=None
        if args.quiet
        else (
            lambda line: print(f"hds-pbd task train-monitor: {line}", file=sys.stderr, flush=True)
        ),
    )
    return result.text()


def _run_build(args: argparse.Namespace) -> str:
    seed = seed_number(args.seed)
    n_seeds = check_count(args.seeds, "--seeds", 1, MAX_SEEDS_PER_PRIMITIVE)
    out = check_output_dir(args.out, "--out")
    result = build_task(
        args.model,
        out,
        seed=seed,
        n_seeds=n_seeds,
        neighbour_events=args.neighbour_events,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    return result.summary()
