"""``hds-pbd learn``: recordings through the Process Monitor into a demonstrations file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from hds_pbd.cli.options import planner_task_file
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS
from hds_pbd.contact.task_contact import load_task_contact
from hds_pbd.fmt import dumps, plural
from hds_pbd.interpreter import learn
from hds_pbd.safeio import check_output_file

__all__ = ["add_learn_parser"]


def add_learn_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``hds-pbd learn REC... --out DEMOS.csv [--monitor ...] [--json]``."""
    p = subparsers.add_parser(
        "learn",
        help="recordings -> Process Monitor -> demonstrations CSV",
        description="Interpret recorded demonstrations into the state paths that "
        "'hds-pbd plan' learns from.",
    )
    p.add_argument("recordings", nargs="+", metavar="REC.csv", help="recordings of demonstrations")
    p.add_argument(
        "--out",
        required=True,
        metavar="DEMOS.csv",
        help="the demonstrations file to write (replaced whole; not one of the recordings)",
    )
    p.add_argument(
        "--task",
        metavar="TASK.yaml|DIR",
        help="check every recognised state against this planner's task (default: spindle); "
        "a task directory that hds-pbd task build made: the recordings are of that task, "
        "read with its geometric monitor",
    )
    p.add_argument(
        "--monitor",
        default=None,
        choices=list(MONITOR_KINDS),
        help=f"the monitor (default: {DEFAULT_MONITOR}; with --task DIR, the learned monitor "
        "hds-pbd task train-monitor DIR trained, else geometric)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=_run_learn)
    return p


def _run_learn(args: argparse.Namespace) -> str:
    from hds_pbd.contact.formations import spindle_task_path
    from hds_pbd.task import load_task

    contact = None
    if args.task is not None and Path(args.task).is_dir():
        contact = load_task_contact(args.task)
    task_path = planner_task_file(args.task) or spindle_task_path()
    check_output_file(args.out, "--out", inputs=[*args.recordings, task_path])
    task = load_task(task_path)
    rows = learn(args.recordings, args.out, monitor=args.monitor, task=task, contact=contact)
    if args.json:
        return dumps({"out": args.out, "demonstrations": rows})
    lines = [f"wrote {args.out} ({plural(len(rows), 'demonstration')})"]
    for row in rows:
        mark = ""
        if "path_matches_truth" in row:
            if row["path_matches_truth"]:
                mark = "  (= truth)"
            else:
                agrees = "agrees with" if row["path_agrees_with_truth"] else "truth"
                mark = f"  ({agrees} {'-'.join(row['truth_path'])})"
        lines.append(f"  {row['demo']}: {'-'.join(row['path'])}{mark}")
    return "\n".join(lines)
