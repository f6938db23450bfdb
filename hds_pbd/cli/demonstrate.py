"""``hds-pbd demonstrate``: simulate a human demonstration and write its recording."""

from __future__ import annotations

import argparse
import math
from typing import Any

from hds_pbd.cli.options import number, seed_number
from hds_pbd.demonstrator import (
    BODY_STRATEGIES,
    HEAD_STRATEGIES,
    _stderr_progress,
    demonstrate,
    parse_strategy,
    summary_text,
)
from hds_pbd.errors import InputError
from hds_pbd.recording import save_recording
from hds_pbd.safeio import check_output_file
from hds_pbd.tolerances import SENSOR_PERIOD_S

__all__ = ["add_demonstrate_parser", "run_demonstrate_command"]


def add_demonstrate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``demonstrate`` subcommand to an ``add_subparsers()`` object.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser, with ``run`` defaulting to :func:`run_demonstrate_command`.
    """
    parser = subparsers.add_parser(
        "demonstrate",
        help="simulate a human demonstration and record it",
        description=(
            "Simulate a human demonstrating the spindle insertion with a head and a body "
            f"strategy (head: {', '.join(HEAD_STRATEGIES)}; body: "
            f"{', '.join(BODY_STRATEGIES)}), or with a sketch of your own (--waypoints), "
            "or any built task (--task DIR) with a sketch of it, and write the recording "
            "(CSV with a JSON header; sensed pose and forces per load cell, velocities, "
            "hand wrench, ground truth)."
        ),
    )
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--strategy",
        metavar="head=NAME,body=NAME",
        help="e.g. head=guided,body=push-forward, its sketch shipped (default: none; this "
        "or --waypoints)",
    )
    what.add_argument(
        "--waypoints",
        metavar="W.yaml",
        help="a sketch of the strategy: the part poses and pushes the hand moves through "
        "(format: hds_pbd.demonstration.waypoints; the shipped ones are under "
        "models/<task>/demonstrations/; default: none; this or --strategy)",
    )
    parser.add_argument(
        "--task",
        metavar="DIR",
        help="a task directory that hds-pbd task build made: its free part, start pose, "
        "sensor noise, load cells and formations (needs --waypoints of its task; default: "
        "the bundled spindle)",
    )
    parser.add_argument("--seed", default="0", metavar="N", help="style and noise seed")
    parser.add_argument("--out", required=True, metavar="REC.csv", help="the recording")
    parser.add_argument(
        "--rate",
        default="200",
        metavar="HZ",
        help="recording rate, Hz: 1000 (every sensor sample) or a divisor of it (default 200)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(run=run_demonstrate_command)
    return parser


def run_demonstrate_command(args: argparse.Namespace) -> str:
    """Run ``hds-pbd demonstrate``; returns the text to print.

    Raises
    ------
    InputError
        On a bad strategy, sketch, seed or rate, or an output path that cannot be written.
    """
    task = getattr(args, "task", None)
    if task is not None and args.waypoints is None:
        raise InputError(
            "a task directory is demonstrated from a sketch of its task: give --waypoints "
            "W.yaml (--strategy names the spindle's)",
            field="--strategy",
            value=args.strategy,
        )
    strategy = parse_strategy(args.strategy) if args.waypoints is None else None
    seed = seed_number(args.seed)
    rate = number(args.rate, "--rate")
    step = 1000.0 / rate if rate > 0 and math.isfinite(rate) else float("nan")
    if not (math.isfinite(step) and step >= 1 and abs(step - round(step)) < 1e-9):
        raise InputError("must be 1000 Hz or a whole divisor of it", field="--rate", value=rate)
    out = check_output_file(args.out, "--out")
    progress = None if args.quiet else _stderr_progress
    rec = demonstrate(
        strategy,
        seed,
        waypoints=args.waypoints,
        record_period=round(step) * SENSOR_PERIOD_S,
        progress=progress,
        task=task,
    )
    try:
        save_recording(rec, out)
    except OSError as e:
        raise InputError(f"cannot write: {e.strerror}", field="--out", value=str(out)) from None
    return summary_text(rec, out)
