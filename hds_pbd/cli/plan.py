"""``hds-pbd plan``: the least-cost event path of a disposition, or of every named one."""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from typing import Any

import pandas as pd

from hds_pbd.cli.options import planner_task_file
from hds_pbd.contact.formations import spindle_task_path
from hds_pbd.costs import (
    DISPOSITIONS,
    EXPLORATION_OFF_WU,
    EXPLORATION_ON_WU,
    CostModel,
    Weights,
    disposition,
    plan_from_demonstrations,
    task_graph,
)
from hds_pbd.demos import Demonstrations, load_demonstrations
from hds_pbd.errors import InputError
from hds_pbd.examples import example_files, example_names
from hds_pbd.fmt import dumps, plural
from hds_pbd.planner import NoPathError, Plan, Planner
from hds_pbd.safeio import check_output_file
from hds_pbd.task import TaskModel, load_task, state_id


def add_plan_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``plan`` subcommand to an ``add_subparsers()`` object."""
    sub = subparsers
    plan = sub.add_parser(
        "plan",
        help="least-cost event path for a disposition",
        description="Plan the least-cost event path from demonstrations and a task model.",
    )
    plan.add_argument(
        "demos",
        nargs="?",
        metavar="DEMOS.csv",
        help="demonstrations: columns demo,step,state[,time][,length]",
    )
    plan.add_argument(
        "--task",
        metavar="TASK.yaml|DIR",
        help="the planner's task: a task YAML, or a task directory that hds-pbd task build "
        "made (default: the bundled spindle task's contact formations)",
    )
    plan.add_argument(
        "--example",
        metavar="NAME",
        help=f"use a bundled example's demonstrations and task ({', '.join(example_names())}; "
        "default: none, DEMOS.csv and --task are read)",
    )
    plan.add_argument(
        "--cost-model",
        default=CostModel.PATH_LENGTH.value,
        choices=[m.value for m in CostModel],
        help="what stands in for time (default: path-length)",
    )
    who = plan.add_mutually_exclusive_group()
    who.add_argument(
        "--disposition", choices=list(DISPOSITIONS), help="a named disposition (default: even)"
    )
    who.add_argument(
        "--weights",
        metavar="t=..,r=..,e=..,n=..,u=..",
        help=f"explicit weights (default: none, the disposition's); keys left out are 0, except u "
        f"({EXPLORATION_OFF_WU:g}: exploration off, or {EXPLORATION_ON_WU:g} with --explore)",
    )
    who.add_argument(
        "--all-dispositions",
        action="store_true",
        help=f"one row per named disposition, exploration off "
        f"(W_u={EXPLORATION_OFF_WU:g}) and on (W_u={EXPLORATION_ON_WU:g})",
    )
    plan.add_argument(
        "--explore",
        action="store_true",
        help=f"exploration on: undemonstrated events cost W_u={EXPLORATION_ON_WU:g} times "
        f"(default {EXPLORATION_OFF_WU:g}: only demonstrated events); an explicit u= in "
        "--weights wins",
    )
    plan.add_argument(
        "--from",
        dest="from_state",
        metavar="STATE",
        help="plan from this state (default: the task's start)",
    )
    plan.add_argument(
        "--database",
        action="store_true",
        help="also print the demonstration database with every cost term",
    )
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument(
        "--plot",
        metavar="FILE.png",
        help="with --all-dispositions: draw graph A with each selected path "
        "(exploration off) in its own colour (PNG or SVG; default: no plot)",
    )
    plan.set_defaults(run=_run_plan)
    return plan


@dataclass
class _Inputs:
    task: TaskModel
    demos: Demonstrations
    model: CostModel


def _load_inputs(args: argparse.Namespace) -> _Inputs:
    if args.example:
        if args.demos or args.task:
            raise InputError(
                "give either --example or DEMOS.csv --task TASK.yaml, not both",
                field="--example",
                value=args.example,
            )
        demos_path, task_path = example_files(args.example)
    else:
        if not args.demos:
            raise InputError("missing DEMOS.csv (or --example NAME)", field="DEMOS.csv")
        demos_path = args.demos
        task_path = planner_task_file(args.task) or spindle_task_path()
    task = load_task(task_path)
    demos = load_demonstrations(demos_path, task)
    return _Inputs(task=task, demos=demos, model=CostModel.parse(args.cost_model))


def _weights(args: argparse.Namespace) -> Weights:
    """The weights the options give: exploration off unless ``--explore`` or ``u=``."""
    if args.weights is not None:
        weights = Weights.parse(args.weights, source="--weights")
        explicit_u = any(
            item.partition("=")[0].strip().lower() == "u" for item in args.weights.split(",")
        )
        if args.explore and not explicit_u:
            weights = weights.explore()
        return weights
    weights = disposition(args.disposition or "even")
    return weights.explore() if args.explore else weights


def _planner(inputs: _Inputs, weights: Weights) -> tuple[Planner, pd.DataFrame]:
    return plan_from_demonstrations(inputs.task, inputs.demos, weights, inputs.model)


def _plan_from(planner: Planner, inputs: _Inputs, state: str, field: str) -> Plan:
    try:
        return planner.plan(state)
    except NoPathError as e:
        raise InputError(
            f"no event path to the goal {inputs.task.goal!r} through the demonstrated events "
            f"of {inputs.demos.source} and the feasible events of {inputs.task.source}",
            source=inputs.task.source,
            field=field,
            value=e.source,
        ) from None


def _from_state(args: argparse.Namespace, task: TaskModel) -> str:
    if args.from_state is None:
        return task.start
    sid = state_id(args.from_state)
    if sid not in task.states:
        raise InputError(
            f"unknown state (not declared in {task.source})", field="--from", value=sid
        )
    return sid


def _num(value: float, width: int = 9) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-".rjust(width)
    if abs(value) >= 1e5 or (0 < abs(value) < 1e-3):
        return f"{value:{width}.3g}"
    return f"{value:{width}.3f}"


def format_plan(plan: Plan, model: CostModel, weights: Weights) -> str:
    """A readable table of the plan's events and their cost terms."""
    lines = [
        f"path    {plan.as_text()}",
        f"cost    {plan.cost:.6g}   ({plural(len(plan.events), 'event')}; "
        f"cost model {model.value}; "
        f"weights {weights.as_text()})",
        "",
    ]
    head = (
        f"{'event':>14}  {'demo':>4} {'N':>3} "
        + " ".join(f"{t:>9}" for t in model.terms)
        + f" {'cost':>11}"
    )
    lines.append(head)
    for ev in plan.events:
        event = f"{ev.source} -> {ev.target}"
        cells = " ".join(_num(ev.terms.get(t, math.nan)) for t in model.terms)
        lines.append(
            f"{event:>14}  {'yes' if ev.demonstrated else 'no':>4} {ev.N:>3} "
            f"{cells} {_num(ev.cost, 11)}"
        )
    if not plan.events:
        lines.append(f"{'(already at the goal)':>14}")
    return "\n".join(lines)


def plan_json(plan: Plan, model: CostModel, weights: Weights) -> dict[str, Any]:
    """The ``--json`` object of one plan."""
    return {
        "path": list(plan.path),
        "cost": plan.cost,
        "cost_model": model.value,
        "weights": weights.as_dict(),
        "events": [ev.as_dict() for ev in plan.events],
    }


def _run_plan(args: argparse.Namespace) -> str:
    if args.plot is not None:
        if not args.all_dispositions:
            raise InputError(
                "draws the paths of --all-dispositions: give that too",
                field="--plot",
                value=args.plot,
            )
        check_output_file(
            args.plot, "--plot", inputs=[args.demos, args.task], suffixes=(".png", ".svg")
        )
    inputs = _load_inputs(args)
    start = _from_state(args, inputs.task)
    if args.all_dispositions:
        if args.explore:
            raise InputError(
                "--all-dispositions shows exploration off and on; --explore is not needed",
                field="--explore",
            )
        return _run_all(args, inputs, start)
    weights = _weights(args)
    planner, db = _planner(inputs, weights)
    plan = _plan_from(planner, inputs, start, "--from" if args.from_state else "start")
    if args.json:
        out = plan_json(plan, inputs.model, weights)
        if args.database:
            out["database"] = json.loads(db.to_json(orient="records"))
        return dumps(out)
    text = format_plan(plan, inputs.model, weights)
    if args.database:
        text += "\n\ndemonstration database\n" + db.to_string(index=False, float_format="%.4g")
    return text


def _run_all(args: argparse.Namespace, inputs: _Inputs, start: str) -> str:
    rows = []
    for name, base in DISPOSITIONS.items():
        row: dict[str, Any] = {"disposition": name, "weights": base.as_dict()}
        for key, wu in (
            ("exploration_off", EXPLORATION_OFF_WU),
            ("exploration_on", EXPLORATION_ON_WU),
        ):
            weights = base.with_u(wu)
            planner, _ = _planner(inputs, weights)
            plan = _plan_from(planner, inputs, start, "--from" if args.from_state else "start")
            row[key] = {
                "path": list(plan.path),
                "cost": plan.cost,
                "events": len(plan.events),
                "undemonstrated": sum(not e.demonstrated for e in plan.events),
                "W_u": wu,
            }
        rows.append(row)
    if args.plot:
        from hds_pbd.plots import plot_graph_a

        graph = task_graph(inputs.task, inputs.demos)
        paths = {r["disposition"]: r["exploration_off"]["path"] for r in rows}
        plot_graph_a(
            graph,
            paths,
            args.plot,
            start=start,
            goal=inputs.task.goal,
            title=f"Graph A and the paths per disposition ({inputs.model.value}, no exploration)",
        )
    if args.json:
        return dumps({"cost_model": inputs.model.value, "from": start, "dispositions": rows})
    w_path = max(
        len("-".join(r[k]["path"])) for r in rows for k in ("exploration_off", "exploration_on")
    )
    w_path = max(w_path, 24)
    off_head = f"no exploration (W_u={EXPLORATION_OFF_WU:g})"
    on_head = f"exploration (W_u={EXPLORATION_ON_WU:g})"
    lines = [
        f"Paths selected from state {start} to {inputs.task.goal} "
        f"(cost model {inputs.model.value}; stressed weight 10, others 1)",
        "",
        f"{'disposition':<15} {off_head:<{w_path}} {'cost':>9}   {on_head:<{w_path}} {'cost':>9}",
    ]
    for r in rows:
        off, on = r["exploration_off"], r["exploration_on"]
        mark = "*" if on["undemonstrated"] else " "
        lines.append(
            f"{r['disposition']:<15} {'-'.join(off['path']):<{w_path}} "
            f"{off['cost']:>9.4g}   {'-'.join(on['path']):<{w_path}} "
            f"{on['cost']:>9.4g} {mark}"
        )
    lines.append("")
    lines.append("* the path uses events that were never demonstrated")
    return "\n".join(lines)
