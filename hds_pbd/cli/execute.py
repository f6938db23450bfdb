"""``hds-pbd execute``: one closed-loop run of a disposition's path on the simulated Scorbot."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hds_pbd.cli.options import seed_number
from hds_pbd.errors import InputError
from hds_pbd.fmt import dumps

__all__ = ["add_execute_parser", "run_execute_command"]


def add_execute_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``execute`` subcommand to an ``add_subparsers()`` object."""
    from hds_pbd.costs import DISPOSITIONS
    from hds_pbd.limits import DEFAULT_TIME_LIMIT_S

    parser = subparsers.add_parser(
        "execute",
        help="run a disposition's path in closed loop on the simulated Scorbot",
        description=(
            "Learn from demonstration recordings (state paths and per-event commands), plan "
            "a disposition's path, and execute it in closed loop: Process Monitor, Event "
            "Path Planner (replanning on unexpected events), Discrete Event Controller and "
            "hybrid force-velocity controller on the Scorbot with hydroelastic contact."
        ),
    )
    parser.add_argument(
        "--demos",
        nargs="+",
        metavar="REC.csv",
        help="demonstration recordings (default: the six bundled ones of the spindle; "
        "required with --task DIR)",
    )
    parser.add_argument(
        "--task",
        metavar="TASK.yaml|DIR",
        help="the planner's task model (default: the spindle task's), or a directory "
        "that hds-pbd task build made: the run is then of that task, on its station, "
        "with its monitor",
    )
    parser.add_argument(
        "--disposition",
        default="even",
        choices=list(DISPOSITIONS),
        help="whose path to plan (default: even)",
    )
    parser.add_argument(
        "--path",
        metavar="S1-S2-...",
        help="follow only this state path (e.g. copy a demonstration), no other events "
        "(default: the disposition's planned path, replanned on unexpected events)",
    )
    parser.add_argument("--seed", default="0", metavar="N", help="perturbation and noise seed")
    parser.add_argument(
        "--perturb",
        metavar="FILE|default",
        help="perturbation distribution YAML, or 'default' for the bundled one; replaces the "
        "scenario's own perturbations (default: the scenario's; the bundled scenarios have "
        "none: no perturbation)",
    )
    parser.add_argument(
        "--scenario",
        default="default",
        help="execution scenario in hds_pbd/data/scenarios/execution.yaml",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        metavar="S",
        help="simulated seconds before the run fails (default: the execution scenario's; "
        f"{DEFAULT_TIME_LIMIT_S:g} s for the bundled ones, as for experiment)",
    )
    parser.add_argument(
        "--explore",
        action="store_true",
        help="plan with exploration on (W_u = 0.3; default 1000: only demonstrated events)",
    )
    parser.add_argument(
        "--log-dir",
        metavar="DIR",
        help="write events.csv and timeline.csv there (default: no logs)",
    )
    parser.add_argument(
        "--meshcat-html",
        metavar="FILE",
        help="write a Meshcat replay of the run (HTML; default: none)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(run=run_execute_command)
    return parser


def run_execute_command(args: argparse.Namespace) -> str:
    """Run ``hds-pbd execute``; returns the text to print."""
    from hds_pbd.cli.options import planner_task_file
    from hds_pbd.execution import (
        execute,
        learn_from_recordings,
        load_perturbation_distribution,
        load_scenario,
        make_planner,
        sample_perturbation,
        save_meshcat_recording,
        start_meshcat_recording,
        task_directory,
        task_overrides,
        write_run_logs,
    )
    from hds_pbd.limits import check_range
    from hds_pbd.safeio import check_output_dir, check_output_file

    seed = seed_number(args.seed)
    inputs = [*(args.demos or []), args.task, args.perturb]
    if args.meshcat_html is not None:
        check_output_file(args.meshcat_html, "--meshcat-html", inputs=inputs)
    if args.log_dir is not None:
        check_output_dir(args.log_dir, "--log-dir")
    dist = load_perturbation_distribution(args.perturb) if args.perturb else None
    task_dir = task_directory(args.task)
    if task_dir is not None and not args.demos:
        raise InputError(
            "a task directory's run learns from its own recordings: give --demos REC.csv ...",
            field="--task",
            value=args.task,
        )
    overrides: dict[str, Any] = dict(task_overrides(task_dir))
    if args.time_limit is not None:
        if not args.time_limit > 0:
            raise InputError("must be > 0", field="--time-limit", value=args.time_limit)
        overrides["time_limit_s"] = check_range(args.time_limit, "time_limit", field="--time-limit")
    if args.explore:
        overrides["exploration"] = True
    scenario = load_scenario(args.scenario, **overrides)
    # --perturb replaces the scenario's perturbations; without it, the scenario's (if any).
    if dist is None:
        dist = scenario.perturbations
    for path in args.demos or []:
        if not Path(path).is_file():
            raise InputError("no such file", source=path, field="--demos")
    if args.path is not None:  # against the task, before the learning
        from hds_pbd.contact.formations import spindle_task_path
        from hds_pbd.task import load_task, state_id

        task = load_task(str(planner_task_file(args.task) or spindle_task_path()))
        unknown = [s for s in args.path.split("-") if state_id(s) not in task.states]
        if unknown:
            raise InputError("not a state of the task", field="--path", value=unknown[0])
    learned = learn_from_recordings(
        args.demos,
        task=args.task,
        monitor=scenario.process_monitor.monitor,
        speed_scale=scenario.controller.speed_scale,
    )
    planner = make_planner(
        learned,
        args.disposition,
        exploration=scenario.planner.exploration,
        cost_model=scenario.planner.cost_model,
        path=args.path,
    )
    perturbation = sample_perturbation(dist, seed)
    meshcat = start_meshcat_recording() if args.meshcat_html else None

    def progress(t: float, label: str) -> None:
        print(f"\r  t = {t:5.1f} s  {label:<24}", end="", file=sys.stderr, flush=True)

    result = execute(
        planner,
        learned.commands,
        scenario,
        perturbation=perturbation,
        meshcat=meshcat,
        progress=None if args.quiet else progress,
        contact_gaps=learned.gaps,
        task=task_dir,
    )
    if not args.quiet:
        print(file=sys.stderr)
    if args.log_dir:
        write_run_logs(result, args.log_dir)
    if meshcat is not None:
        save_meshcat_recording(meshcat, args.meshcat_html)
    summary = result.summary()
    summary["disposition"] = args.disposition
    summary["seed"] = seed
    summary["perturbation"] = perturbation.as_dict()
    if args.json:
        return dumps(summary)
    lines = [
        f"{'success' if result.success else 'failure'}: {result.reason}",
        f"planned path   {result.path}",
        f"realised path  {result.realised_path}",
        f"execution time {result.execution_time:.2f} s (simulated), wall {result.wall_time:.1f} s",
        f"events {result.events}, replans {result.replans}, "
        f"max fixture force {result.max_force:.1f} N",
        "compute time   "
        + ", ".join(f"{k} {v:.2f} s" for k, v in result.compute.items())
        + f" (total {result.compute_time:.2f} s)",
    ]
    return "\n".join(lines)
