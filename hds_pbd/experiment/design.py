"""The design of an experiment: which paths are tried, the trials' specs and seeds, and
what each path is made of.

The ``copy`` baseline is the most frequent demonstration, replayed verbatim. Trial ``k``
has the same perturbation seed on every path (common random numbers), so that the paths
are compared on the same perturbations.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hds_pbd.contact.monitor_api import DEFAULT_MONITOR
from hds_pbd.costs import DISPOSITIONS, EXPLORATION_OFF_WU, EXPLORATION_ON_WU, CostModel
from hds_pbd.demos import Demonstrations
from hds_pbd.errors import InputError
from hds_pbd.execution import without_loops
from hds_pbd.experiment.report import PathStory
from hds_pbd.task import TaskModel

COPY = "copy"
"""The baseline's path name: the most frequent demonstration, copied verbatim."""


DEFAULT_DISPOSITIONS = ("time", "reliability", "effort", "even")
"""The dispositions of seed 001's Table 2 (W_r stands for W_r and W_n, as there)."""


def most_frequent_demonstration(demos: Demonstrations) -> tuple[str, ...]:
    """The demonstrated state path (loops cut out) shown most often; on a tie, the first."""
    if not demos.demos:
        raise InputError("no demonstrations", source=demos.source)
    paths = [tuple(without_loops(d.path)) for d in demos.demos]
    counts = Counter(paths)
    top = max(counts.values())
    return next(p for p in paths if counts[p] == top)


def experiment_paths(
    demos: Demonstrations,
    task: TaskModel,
    *,
    dispositions: Sequence[str] = DEFAULT_DISPOSITIONS,
    cost_model: str | CostModel = CostModel.PATH_LENGTH,
    w_u: float = EXPLORATION_OFF_WU,
    copy: bool = True,
) -> dict[str, str]:
    """The path each disposition selects, and the ``copy`` baseline's.

    Parameters
    ----------
    demos, task
        The demonstrations and the task model the planner learns from.
    dispositions
        Names in :data:`hds_pbd.costs.DISPOSITIONS`.
    cost_model
        ``path-length`` or ``measured-time``.
    w_u
        Weight of undemonstrated events (default: exploration off).
    copy
        Add ``"copy"``: the most frequent demonstration's path.

    Returns
    -------
    dict
        Path name -> path text (``"2-62-20-1"``), in the order given, ``copy`` last.

    Raises
    ------
    InputError
        On an unknown disposition, or when no path reaches the goal.
    """
    from hds_pbd.costs import disposition, plan_from_demonstrations, task_graph
    from hds_pbd.planner import NoPathError

    model = CostModel.parse(cost_model)
    graph = task_graph(task, demos)
    out: dict[str, str] = {}
    for name in dispositions:
        weights = disposition(name).with_u(w_u)
        planner, _ = plan_from_demonstrations(task, demos, weights, model, graph=graph)
        try:
            out[name] = planner.plan(task.start).as_text()
        except NoPathError:
            raise InputError(
                f"no event path from {task.start!r} to the goal {task.goal!r}",
                source=demos.source,
                field="--dispositions",
                value=name,
            ) from None
    if copy:
        out[COPY] = "-".join(most_frequent_demonstration(demos))
    return out


def trial_seed(base_seed: int, trial: int) -> int:
    """The perturbation seed of trial ``trial``: the same on every path, independent across
    trials and base seeds (a 32-bit word of ``numpy.random.SeedSequence([base, trial])``)."""
    import numpy as np

    return int(np.random.SeedSequence([base_seed, trial]).generate_state(1)[0])


def experiment_specs(
    paths: dict[str, str],
    *,
    trials: int,
    seed: int,
    settings: dict[str, Any],
    log_root: Path | None = None,
    replays: bool = False,
) -> list[dict[str, Any]]:
    """One spec per (path, trial) for :func:`hds_pbd.execution.run_trial`.

    Each spec has ``path_name``, ``trial``, ``seed`` (:func:`trial_seed`), ``base_seed``,
    ``disposition`` (``None`` for ``copy``), ``weights`` (the disposition's, exploration off
    unless ``settings["explore"]``; ``None`` for ``copy``), ``path`` (``copy`` only: the one
    path it may follow), ``planned_path``, ``config`` (the execution's overrides:
    ``time_limit_s``, ``cost_model``, ``monitor``, ``exploration``), the ``settings`` other
    than ``seed`` and
    ``trial_fn`` (``demos``, ``demo_monitor``, ``task``, ``perturb``, ``time_limit``,
    ``cost_model``, ``monitor`` and ``scenario``, the execution scenario the overrides
    apply to), and ``log_dir``
    (trial 0 of each path, under ``log_root``; ``None`` otherwise), and ``replay``
    (``replays`` and a ``log_dir``: the trial also writes a Meshcat replay there).
    """
    specs = []
    explore = bool(settings.get("explore", False))
    w_u = EXPLORATION_ON_WU if explore else EXPLORATION_OFF_WU
    for name, path in paths.items():
        weights = None if name == COPY else DISPOSITIONS[name].with_u(w_u)
        for k in range(trials):
            log_dir = None
            if log_root is not None and k == 0:
                log_dir = str(log_root / name / f"trial{k:03d}")
            specs.append(
                {
                    **{key: v for key, v in settings.items() if key not in ("trial_fn", "seed")},
                    "path_name": name,
                    "trial": k,
                    "seed": trial_seed(seed, k),
                    "base_seed": seed,
                    "disposition": None if name == COPY else name,
                    "weights": None if weights is None else weights.as_dict(),
                    "path": path if name == COPY else None,
                    "planned_path": path,
                    "config": {
                        "time_limit_s": settings["time_limit"],
                        "cost_model": settings["cost_model"],
                        "monitor": settings.get("monitor", DEFAULT_MONITOR),
                        "exploration": explore,
                    },
                    "log_dir": log_dir,
                    "replay": replays and log_dir is not None,
                }
            )
    return specs


def demonstrated_strategies(
    demos: Demonstrations, recordings: Sequence[str | Path] | None = None
) -> dict[str, tuple[tuple[str, ...], str]]:
    """Each demonstration's state path and strategy (``"head=...,body=..."``, or a sketch's
    name), for those named as a recording whose strategy is known: one of ``recordings``
    (its header's ``strategy``; a demonstration is named after its recording's file), else
    a shipped recording (``demo1``, ...)."""
    if recordings is not None:
        from hds_pbd.recording import load_recording

        known = {}
        for path in recordings:
            strategy = load_recording(path).header.get("strategy")
            if isinstance(strategy, str) and strategy:
                known[Path(path).stem] = strategy
    else:
        from hds_pbd.demonstrator import default_demonstrations_dir

        index = default_demonstrations_dir() / "index.json"
        known = {Path(e["file"]).stem: e["strategy"] for e in json.loads(index.read_text())}
    return {d.name: (d.path, known[d.name]) for d in demos.demos if d.name in known}


def path_stories(
    task: TaskModel,
    demos: Demonstrations,
    paths: dict[str, str],
    cost_model: str | CostModel,
    w_u: float = EXPLORATION_OFF_WU,
    recordings: Sequence[str | Path] | None = None,
) -> list[PathStory]:
    """What each disposition's path is made of and why it was selected (see
    :mod:`hds_pbd.explain`); ``copy`` is the most frequent demonstration. The strategies
    are named from ``recordings`` (default the shipped ones,
    :func:`demonstrated_strategies`)."""
    from hds_pbd.explain import deciding_terms, strategies_of

    shown = demonstrated_strategies(demos, recordings)
    planned = {name: path for name, path in paths.items() if name != COPY}
    out = []
    for name, path in paths.items():
        head, body = strategies_of(path.split("-"), shown)
        if name == COPY:
            out.append(PathStory(name, path, head, body, "the most frequent demonstration"))
            continue
        _, comparisons = deciding_terms(
            task, demos, cost_model, name, planned, DISPOSITIONS[name].with_u(w_u)
        )
        why = "; ".join(c.as_text() for c in comparisons) or "no other path to compare"
        out.append(PathStory(name, path, head, body, why))
    return out
