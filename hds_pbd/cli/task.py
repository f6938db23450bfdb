"""``hds-pbd task``: build a task directory from a task model file.

``hds-pbd task build MODEL.yaml --out DIR [--seed N] [--seeds N] [--neighbour-events]``
enumerates the task's contact formations and writes into ``DIR`` the formation catalogue
(``formations.json``), the planner's task (``task.yaml``), the contact sheet
(``formations.png``), a copy of the model, the plant's SDFormat models (``models/``) and
``build.json`` (the model's path and SHA-256, the seed, the counts); see
:mod:`hds_pbd.contact.task_build`. The same seed gives
the same files. Progress (how the formation count grows as the sampling goes on) goes to
stderr, the summary to stdout.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from hds_pbd.cli.options import seed_number
from hds_pbd.contact.task_build import DEFAULT_SEEDS, build_task
from hds_pbd.limits import MAX_SEEDS_PER_PRIMITIVE, check_count
from hds_pbd.safeio import check_output_dir

__all__ = ["add_task_parser"]


def add_task_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``hds-pbd task build MODEL.yaml --out DIR [--seed N] [--seeds N]``.

    Parameters
    ----------
    subparsers
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The ``task`` subparser (its own subcommand: ``build``).
    """
    p = subparsers.add_parser(
        "task",
        help="build a task directory from a task model file",
        description="Work on a task model file (docs/task_model.md).",
    )
    actions = p.add_subparsers(
        dest="task_command", metavar="ACTION", parser_class=type(p), help="what to do: build"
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
    return p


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
