"""``hds-pbd experiment``: Monte Carlo trials of each disposition's path, and the report.

``hds-pbd experiment --trials M [--workers K] [--dask tcp://HOST:PORT] --out DIR`` plans
the path of each named disposition (exploration off) from the demonstrations, adds the
``copy`` baseline (the most frequent demonstration, replayed verbatim), runs ``M`` trials of
each with seeded perturbations, and writes ``DIR/results.csv`` (one row per trial, as each
finishes), ``DIR/report.md`` and ``DIR/report.html``. Run again with the same ``--out`` it
does only the trials that are missing.

Trial ``k`` has the same perturbation seed on every path (common random numbers), so the
paths are compared on the same perturbations. Trial 0 of each path is logged (event log,
timeline, Meshcat replay where the trial writes one) for the report.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hds_pbd.cli.options import positive_number, seed_number
from hds_pbd.contact.monitor_api import DEFAULT_MONITOR, MONITOR_KINDS
from hds_pbd.costs import DISPOSITIONS, EXPLORATION_OFF_WU, EXPLORATION_ON_WU, CostModel
from hds_pbd.errors import InputError
from hds_pbd.execution import without_loops
from hds_pbd.experiment.design import (
    COPY,
    DEFAULT_DISPOSITIONS,
    demonstrated_strategies,
    experiment_paths,
    experiment_specs,
    most_frequent_demonstration,
    path_stories,
    trial_seed,
)
from hds_pbd.fmt import plural
from hds_pbd.limits import (
    DEFAULT_TIME_LIMIT_S,
    MAX_TRIALS,
    MAX_WORKERS,
    check_count,
    check_range,
    default_workers,
)
from hds_pbd.safeio import DirLock, check_output_dir, read_bounded, write_text_atomic

__all__ = [
    "COPY",
    "DEFAULT_DISPOSITIONS",
    "DEFAULT_TRIAL_FN",
    "add_experiment_parser",
    "demonstrated_strategies",
    "experiment_paths",
    "experiment_specs",
    "format_summary",
    "load_trial_fn",
    "most_frequent_demonstration",
    "path_stories",
    "run_experiment_command",
    "trial_seed",
    "without_loops",
]

DEFAULT_TRIAL_FN = "hds_pbd.execution:run_trial"


# Settings that must not change between a run and its resumption (the results would mix).
_FIXED = (
    "seed",
    "scenario",
    "monitor",
    "perturb",
    "perturb_sha256",
    "time_limit",
    "demos",
    "demo_monitor",
    "task",
    "recordings",
    "cost_model",
    "explore",
    "trial_fn",
)


def add_experiment_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``experiment`` subcommand to an ``add_subparsers()`` object.

    Parameters
    ----------
    subparsers
        What ``ArgumentParser.add_subparsers`` returned.

    Returns
    -------
    argparse.ArgumentParser
        The new subparser, with ``run`` defaulting to :func:`run_experiment_command`.
    """
    p = subparsers.add_parser(
        "experiment",
        help="Monte Carlo trials of each disposition's path, and their report",
        description=(
            "Run M closed-loop trials of each disposition's path and of the most frequent "
            "demonstration (copy), with seeded perturbations, on local worker processes or "
            "a Dask cluster; write DIR/results.csv and DIR/report.md (and .html) beside "
            "seed 001's Table 2. Rerun with the same --out to resume."
        ),
    )
    p.add_argument("--out", required=True, metavar="DIR", help="results and report directory")
    p.add_argument(
        "--trials", default="10", metavar="M", help="trials per path (default: 10, as seed 001)"
    )
    p.add_argument(
        "--workers",
        metavar="K",
        help="local worker processes (default: the machine's cores; 0: in this process)",
    )
    p.add_argument(
        "--dask",
        metavar="tcp://HOST:PORT",
        help="run each trial as a task on this Dask scheduler (needs hds_pbd[dask]; default: "
        "none, local worker processes)",
    )
    p.add_argument(
        "--demos",
        metavar="DEMOS.csv",
        help="demonstrations the trials plan from (default: learned from the shipped "
        "recordings into DIR/demos.csv)",
    )
    p.add_argument(
        "--scenario",
        default="default",
        metavar="NAME",
        help="the execution scenario in hds_pbd/data/scenarios/execution.yaml the trials run with "
        "(default: default; paper: no restarts and no support localiser, the loop of "
        "seed 001)",
    )
    p.add_argument(
        "--monitor",
        default=None,
        choices=list(MONITOR_KINDS),
        help=f"the Process Monitor in the loop (default: {DEFAULT_MONITOR}; with --task DIR, "
        "the task's)",
    )
    p.add_argument(
        "--demo-monitor",
        choices=list(MONITOR_KINDS),
        help="the monitor that reads the shipped recordings, into DIR/demos.csv (without "
        "--demos) and into the per-event commands (default: --monitor's)",
    )
    p.add_argument(
        "--task",
        metavar="TASK.yaml|DIR",
        help="the planner's task model (default: the bundled spindle task), or a directory "
        "that hds-pbd task build made: the trials are then of that task, on its station, "
        "learned from --recordings",
    )
    p.add_argument(
        "--recordings",
        nargs="+",
        metavar="REC.csv",
        help="the demonstration recordings the per-event commands (and, without --demos, "
        "the state paths) are learned from (default: the six bundled ones of the spindle; "
        "required with --task DIR)",
    )
    p.add_argument(
        "--perturb",
        metavar="FILE|default",
        help="the perturbations drawn per trial, as the execution reads them; replaces the "
        "scenario's own (default: the scenario's if it has any, else default, the bundled "
        "file)",
    )
    p.add_argument(
        "--time-limit",
        metavar="S",
        help="simulated seconds before a trial fails (default: the execution scenario's; "
        f"{DEFAULT_TIME_LIMIT_S:g} s for the bundled ones, as for execute)",
    )
    p.add_argument(
        "--dispositions",
        default=",".join(DEFAULT_DISPOSITIONS),
        metavar="a,b,c",
        help=f"named dispositions to try (default: {','.join(DEFAULT_DISPOSITIONS)}; "
        f"choose from {', '.join(DISPOSITIONS)})",
    )
    p.add_argument("--seed", default="0", metavar="N", help="base perturbation seed (default: 0)")
    p.add_argument(
        "--cost-model",
        default=CostModel.PATH_LENGTH.value,
        choices=[m.value for m in CostModel],
        help="what stands in for time when planning (default: path-length)",
    )
    p.add_argument(
        "--trial-fn",
        default=DEFAULT_TRIAL_FN,
        metavar="MODULE:FUNCTION",
        help=f"the trial function, spec -> row (default: {DEFAULT_TRIAL_FN})",
    )
    p.add_argument(
        "--explore",
        action="store_true",
        help=f"plan with exploration on (W_u = {EXPLORATION_ON_WU:g}; default "
        f"{EXPLORATION_OFF_WU:g}: only demonstrated events)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.add_argument(
        "--no-copy", action="store_true", help="leave out the copy-a-demonstration baseline"
    )
    p.add_argument(
        "--no-replays",
        action="store_true",
        help="no Meshcat replay of trial 0 of each path (a few MB each)",
    )
    p.set_defaults(run=run_experiment_command)
    return p


def load_trial_fn(text: str) -> Callable[[dict], dict]:
    """The function ``MODULE:FUNCTION`` names (it must be top level, to be picklable)."""
    module_name, sep, fn_name = text.partition(":")
    if not sep or not module_name or not fn_name:
        raise InputError("expected MODULE:FUNCTION", field="--trial-fn", value=text)
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise InputError(
            f"cannot import the trial function's module ({e})", field="--trial-fn", value=text
        ) from None
    fn = getattr(module, fn_name, None)
    if not callable(fn):
        raise InputError(f"{module_name} has no function {fn_name}", field="--trial-fn", value=text)
    return fn


def _dispositions(text: str) -> list[str]:
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if not names:
        raise InputError("no disposition given", field="--dispositions", value=text)
    for name in names:
        if name not in DISPOSITIONS:
            raise InputError(
                f"unknown disposition (choose from {', '.join(DISPOSITIONS)})",
                field="--dispositions",
                value=name,
            )
    if len(set(names)) != len(names):
        raise InputError("a disposition is named twice", field="--dispositions", value=text)
    return names


def _check_scenario(name: str) -> Any:
    """The execution scenario ``name`` of the bundled ``hds_pbd/data/scenarios/execution.yaml``
    (a :class:`~hds_pbd.station.scenario.Scenario`); refused if the file lacks it."""
    from hds_pbd.execution import load_scenario

    try:
        return load_scenario(name)
    except InputError as e:
        if e.field is not None:  # the scenario exists and has a bad field: say which
            raise
        raise InputError(e.message, e.source, field="--scenario", value=name) from None


def _perturbation_digest(perturb: str | None, scenario: str) -> str:
    """SHA-256 of the perturbation distribution file (``"default"``: the bundled one), or
    for ``None`` of the scenario's own distribution (as Drake's ``yaml_dump_typed``
    writes it)."""
    import hashlib

    if perturb is None:
        from pydrake.common.yaml import yaml_dump_typed

        from hds_pbd.execution import load_scenario

        text = yaml_dump_typed(load_scenario(scenario).perturbations)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()
    from hds_pbd.execution import perturbation_file

    return hashlib.sha256(perturbation_file(perturb).read_bytes()).hexdigest()


def _default_demos(
    out: Path,
    monitor: str = DEFAULT_MONITOR,
    recordings: list[str] | None = None,
    task_dir: str | None = None,
) -> str:
    """The recordings (default the shipped ones), learned once by ``monitor`` into
    ``out/demos.csv`` (with a task directory, as ``hds-pbd learn --task DIR`` does)."""
    demos = out / "demos.csv"
    if not demos.is_file():
        from hds_pbd.demonstrator import default_demonstrations_dir
        from hds_pbd.interpreter import learn

        if recordings is None:
            recordings = sorted(str(p) for p in default_demonstrations_dir().glob("demo*.csv"))
        contact = None
        if task_dir is not None:
            from hds_pbd.contact.task_contact import load_task_contact

            contact = load_task_contact(task_dir)
        learn(recordings, str(demos), monitor=monitor, contact=contact)
    return str(demos)


def _check_settings(out: Path, settings: dict[str, Any], paths: dict[str, str]) -> None:
    """Refuse to resume a results file made with other settings; else record them."""
    file = out / "experiment.json"
    if file.exists() or file.is_symlink():
        before = _read_settings(file)
        for key in _PATH_KEYS:
            if key in before and _same_input(before[key], settings[key], out):
                before[key] = settings[key]
        for key in _FIXED:
            if key == "perturb_sha256" and key in before and before[key] != settings[key]:
                raise InputError(
                    f"{out} holds trials drawn from other contents of this perturbation "
                    "file; give another --out",
                    field="--perturb",
                    value=settings["perturb"],
                )
            if key in before and before[key] != settings[key]:
                raise InputError(
                    f"{out} holds trials run with {key} = {before[key]!r}; "
                    "give another --out or the same settings",
                    field=f"--{key.replace('_', '-')}",
                    value=settings[key],
                )
        for name, path in before.get("paths", {}).items():
            if name in paths and paths[name] != path:
                raise InputError(
                    f"{out} holds trials of the path {path} for {name}, which now plans "
                    f"{paths[name]}; give another --out",
                    field="--dispositions",
                    value=name,
                )
        merged = {**before.get("paths", {}), **paths}
    else:
        merged = dict(paths)
    write_text_atomic(file, json.dumps({**settings, "paths": merged}, indent=2) + "\n")


_PATH_KEYS = ("demos", "task")
"""The settings that name an input file (compared as files, not as spellings)."""


def _read_settings(file: Path) -> dict[str, Any]:
    """The settings of an earlier run, or :class:`InputError` naming the file."""
    raw = read_bounded(file, "settings file", limit=16 * 1024 * 1024)
    try:
        before = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
        raise InputError(
            f"not a readable settings file ({type(e).__name__}); remove it only if the "
            "results beside it are of the same settings, or give another --out",
            source=str(file),
        ) from None
    if not isinstance(before, dict) or not isinstance(before.get("paths", {}), dict):
        raise InputError(
            "not a settings file (a JSON object with the run's settings); give another --out",
            source=str(file),
        )
    return before


def _same_input(stored: Any, now: str, out: Path) -> bool:
    """Whether a stored input path (relative to ``out``, to the directory the run was
    started in, or absolute) names the same file as ``now``."""
    if not isinstance(stored, str):
        return False
    if stored == now:
        return True
    target = out / now if not Path(now).is_absolute() else Path(now)
    for candidate in (Path(stored), out / stored):
        try:
            if candidate.exists() and os.path.samefile(candidate, target):
                return True
        except OSError:
            continue
    return False


def _diagram_svg(
    logs: dict[str, Path],
    out: Path,
    trial_fn_name: str,
    recordings: list[str] | None = None,
    task_dir: str | None = None,
) -> tuple[Path | None, str | None]:
    """The execution diagram's SVG (one a trial logged, else drawn once here) and, when
    there is none, why.

    Drawn (with the ``even`` planner) only for the default trial function and only where
    Graphviz's ``dot`` is installed. Never raises: the report goes on without the diagram.
    """
    for log in logs.values():
        if (log / "diagram.svg").is_file():
            return log / "diagram.svg", None
    svg = out / "diagram.svg"
    if svg.is_file():
        return svg, None
    if trial_fn_name != DEFAULT_TRIAL_FN:
        return None, f"no execution diagram: the trial function is {trial_fn_name}"
    try:
        from hds_pbd.execution import (
            MakeExecutionDiagram,
            learn_from_recordings,
            load_scenario,
            make_planner,
            task_overrides,
        )
        from hds_pbd.render import RenderDiagram

        learned = learn_from_recordings(recordings, task=task_dir)
        diagram, _ = MakeExecutionDiagram(
            load_scenario(**task_overrides(task_dir)),
            make_planner(learned, "even"),
            learned.commands,
            task=task_dir,
        )
        drawn = RenderDiagram(diagram, svg, max_depth=1)
    except Exception as e:  # noqa: BLE001 (the diagram is a picture, not a result)
        return None, f"no execution diagram: drawing it failed ({type(e).__name__}: {e})"
    if drawn.suffix != ".svg":
        return None, f"no execution diagram as SVG (Graphviz's dot is missing): see {drawn}"
    return drawn, None


def format_summary(summary: Any) -> str:
    """The lines ``hds-pbd experiment`` prints: one per path."""
    width = max([len("path name")] + [len(n) for n in summary["path_name"]])
    pw = max([len("path")] + [len(p) for p in summary["path"]])
    lines = [
        f"{'path name':<{width}}  {'path':<{pw}}  {'success':>7}  {'rate [95 % CI]':>18}  "
        f"{'exec (s)':>8}  {'compute (s)':>11}  {'infra':>5}"
    ]
    for _, s in summary.iterrows():
        ci = f"{s['success_rate']:.2f} [{s['ci_low']:.2f}, {s['ci_high']:.2f}]" if s["n"] else "-"
        ex = "-" if math.isnan(s["exec_time_mean"]) else f"{s['exec_time_mean']:.1f}"
        cp = "-" if math.isnan(s["compute_time_mean"]) else f"{s['compute_time_mean']:.2f}"
        lines.append(
            f"{s['path_name']:<{width}}  {s['path']:<{pw}}  "
            f"{str(s['successes']) + '/' + str(s['n']):>7}  {ci:>18}  {ex:>8}  {cp:>11}  "
            f"{s['infra_failures']:>5}"
        )
    return "\n".join(lines)


def run_experiment_command(args: argparse.Namespace) -> str | tuple[str, int]:
    """Run ``hds-pbd experiment``; returns the text to print, with exit status 2 when
    trials failed for an infrastructure reason (``(text, 2)``; the report is written).

    Every option is checked before any work; the output directory is locked for the run
    (:class:`~hds_pbd.safeio.DirLock`), and ``SIGTERM`` stops it as Ctrl-C does.

    Raises
    ------
    InputError
        On a bad option, demonstrations or task file, a disposition without a path, an
        output directory holding trials of other settings, a trial function that cannot
        be imported, or a Dask scheduler that cannot be reached.
    """
    from hds_pbd.execution import load_perturbation_distribution

    trials = check_count(args.trials, "--trials", 1, MAX_TRIALS)
    workers = (
        default_workers()
        if args.workers is None
        else check_count(args.workers, "--workers", 0, MAX_WORKERS)
    )
    seed = seed_number(args.seed)
    time_limit = (
        None
        if args.time_limit is None
        else check_range(
            positive_number(args.time_limit, "--time-limit"), "time_limit", field="--time-limit"
        )
    )
    if args.dask is not None:
        _check_dask_address(args.dask)
    scenario = getattr(args, "scenario", None) or "default"
    chosen = _check_scenario(scenario)
    if time_limit is None:
        time_limit = chosen.run.time_limit_s
    names = _dispositions(args.dispositions)
    perturb = getattr(args, "perturb", None)
    if perturb is None:  # the scenario's perturbations (None), else the bundled file's
        perturb = None if chosen.perturbations is not None else "default"
    elif perturb != "default":
        if not Path(perturb).is_file():
            raise InputError("no such perturbation file", field="--perturb", value=perturb)
        perturb = str(Path(perturb).resolve())
        load_perturbation_distribution(perturb)  # its ranges, before any work
    trial_fn = load_trial_fn(args.trial_fn)
    out = check_output_dir(args.out, "--out")
    lock = DirLock(out).acquire()
    previous = _stop_on_sigterm()
    try:
        return _run_locked(
            args, out, trials, workers, seed, time_limit, scenario, names, perturb, trial_fn
        )
    finally:
        lock.release()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _stop_on_sigterm() -> Any:
    """Make ``SIGTERM`` (a plain ``kill``) stop the run as Ctrl-C does: the trials under way
    end, the finished ones stay in the results, the lock is released. Returns the handler
    it replaced (``None`` outside the main thread, where signals cannot be handled)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, stop)


def _check_dask_address(address: str) -> None:
    """Refuse a Dask scheduler address that is not ``[PROTOCOL://]HOST:PORT``."""
    import re

    if not re.fullmatch(
        r"([a-z][a-z0-9+.-]*://)?[A-Za-z0-9_.\-\[\]:]*[A-Za-z0-9\]]:\d{1,5}", address.strip()
    ):
        raise InputError(
            "not a scheduler address (expected tcp://HOST:PORT)", field="--dask", value=address
        )


def _stored(path: str, out: Path) -> str:
    """How a settings file names an input: relative to ``out`` when inside it (so the
    directory may move), else resolved (so the spelling of ``--out`` does not matter)."""
    full = Path(path).resolve()
    try:
        return full.relative_to(out.resolve()).as_posix()
    except ValueError:
        return str(full)


def _run_locked(
    args: argparse.Namespace,
    out: Path,
    trials: int,
    workers: int,
    seed: int,
    time_limit: float,
    scenario: str,
    names: list[str],
    perturb: str | None,
    trial_fn: Callable[[dict], dict],
) -> str | tuple[str, int]:
    from hds_pbd.cli.options import planner_task_file
    from hds_pbd.contact.formations import spindle_task_path
    from hds_pbd.contact.task_contact import load_task_contact, monitor_kind
    from hds_pbd.demos import load_demonstrations
    from hds_pbd.execution import task_directory
    from hds_pbd.experiment.report import write_report
    from hds_pbd.experiment.runner import run_trials
    from hds_pbd.experiment.stats import summarise
    from hds_pbd.task import load_task

    task_dir = task_directory(args.task)
    recordings = getattr(args, "recordings", None)
    if recordings is not None:
        for path in recordings:
            if not Path(path).is_file():
                raise InputError("no such file", source=path, field="--recordings")
        recordings = [str(Path(r).resolve()) for r in recordings]
    monitor = getattr(args, "monitor", None)
    if task_dir is not None:
        if recordings is None:
            raise InputError(
                "a task directory's trials learn from its own recordings: give "
                "--recordings REC.csv ...",
                field="--task",
                value=args.task,
            )
        task_dir = str(Path(task_dir).resolve())
        contact = load_task_contact(task_dir)
        monitor = monitor_kind(monitor, contact)
        demo_monitor = monitor_kind(getattr(args, "demo_monitor", None) or monitor, contact)
        title = f"Monte Carlo trials of the {contact.geometry.task.name} task per disposition"
    else:
        monitor = monitor or DEFAULT_MONITOR
        demo_monitor = getattr(args, "demo_monitor", None) or monitor
    task_path = str(Path(planner_task_file(args.task) or spindle_task_path()).resolve())
    task = load_task(task_path)
    demos_path = (
        str(Path(args.demos).resolve())
        if args.demos
        else str(Path(_default_demos(out, demo_monitor, recordings, task_dir)).resolve())
    )
    demos = load_demonstrations(demos_path, task)
    explore = bool(getattr(args, "explore", False))
    paths = experiment_paths(
        demos,
        task,
        dispositions=names,
        cost_model=args.cost_model,
        w_u=EXPLORATION_ON_WU if explore else EXPLORATION_OFF_WU,
        copy=not getattr(args, "no_copy", False),
    )
    stories = path_stories(
        task,
        demos,
        paths,
        args.cost_model,
        EXPLORATION_ON_WU if explore else EXPLORATION_OFF_WU,
        recordings,
    )
    settings = {
        "seed": seed,
        "scenario": scenario,
        "perturb": perturb,  # None: the scenario's own perturbations
        # The file's contents too: the bundled default may change between versions.
        "perturb_sha256": _perturbation_digest(perturb, scenario),
        "time_limit": time_limit,
        "demos": _stored(demos_path, out),
        "monitor": monitor,
        "demo_monitor": demo_monitor,
        "task": _stored(task_dir or task_path, out),
        "recordings": recordings,
        "cost_model": CostModel.parse(args.cost_model).value,
        "explore": explore,
        "trial_fn": args.trial_fn,
    }
    _check_settings(out, settings, paths)
    specs = experiment_specs(
        paths,
        trials=trials,
        seed=seed,
        settings={**settings, "demos": demos_path, "task": task_dir or task_path},
        log_root=out / "logs",
        replays=not getattr(args, "no_replays", False),
    )
    try:
        results = run_trials(
            trial_fn,
            specs,
            out / "results.csv",
            workers=workers,
            dask_address=args.dask,
            progress=not args.no_progress,
        )
    except ConnectionError as e:
        raise InputError(str(e), field="--dask", value=args.dask) from None
    except ImportError as e:
        field = "--dask" if args.dask else "--out"
        raise InputError(str(e), field=field, value=args.dask or args.out) from None
    keys = {(s["path_name"], s["trial"]) for s in specs}
    results = results[[k in keys for k in zip(results["path_name"], results["trial"])]]

    from hds_pbd.costs import task_graph
    from hds_pbd.plots import plot_graph_a

    graph_png = plot_graph_a(
        task_graph(task, demos),
        {name: path.split("-") for name, path in paths.items()},
        out / "graph_a.png",
        start=task.start,
        goal=task.goal,
        title=f"Graph A and the paths of the experiment ({'' if explore else 'no '}exploration)",
    )
    logs = {
        name: out / "logs" / name / "trial000"
        for name in paths
        if (out / "logs" / name / "trial000").is_dir()
    }
    where = (
        f"Dask scheduler {args.dask}"
        if args.dask
        else "this process"
        if workers == 0
        else f"{workers} local worker process{'es' if workers != 1 else ''}"
    )
    drawn = f"`{perturb}`" if perturb is not None else f"of scenario `{scenario}`"
    notes = [
        f"{plural(trials, 'trial')} per path on {where}; trial function `{args.trial_fn}`; "
        f"perturbations {drawn} with base seed {seed} (trial k has the same seed on every "
        f"path); execution scenario `{scenario}`; time limit {time_limit:g} s; cost model "
        f"{settings['cost_model']}, exploration {'on' if explore else 'off'}; "
        f"Process Monitor `{settings['monitor']}` in the loop, "
        f"`{settings['demo_monitor']}` reading the demonstrations. Demonstrations "
        f"`{demos_path}`; task `{task_dir or task_path}`"
        + (f"; recordings {', '.join(f'`{r}`' for r in recordings)}." if recordings else "."),
    ]
    diagram, why_not = _diagram_svg(logs, out, args.trial_fn, recordings, task_dir)
    if why_not:
        notes.append(why_not.replace("`", "'"))
    md = write_report(
        results,
        out,
        paths=paths,
        graph_png=graph_png,
        diagram_svg=diagram,
        trial_logs=logs,
        notes=notes,
        stories=stories,
        # Seed 001's Table 2 and its pattern are the spindle's.
        **({} if task_dir is None else {"paper_table": (), "title": title}),
    )
    summary = summarise(results, list(paths))
    summary["path"] = [paths[n] for n in summary["path_name"]]
    text = (
        format_summary(summary)
        + f"\n\nwrote {md} and {md.with_suffix('.html')} ({plural(len(results), 'trial')} in "
        f"{out / 'results.csv'})"
    )
    infra = int(results["infra_failure"].sum()) if len(results) else 0
    if infra:
        # The report is written, but the run did not measure what it was asked to.
        print(
            f"hds-pbd: error: {out / 'results.csv'}: infra_failure = {infra}: "
            f"{plural(infra, 'trial')} failed for an infrastructure reason (a worker or the "
            "cluster died); see the reason column, then run again to retry them",
            file=sys.stderr,
        )
        return text, 2
    return text
