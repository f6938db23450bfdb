"""Closed-loop execution: a run of the execution station, and the outcome of a run.

The station (:func:`hds_pbd.station.execution.MakeExecutionDiagram`) wires::

    plant (Scorbot + spindle + supports, hydroelastic) -> sensors
      -> Process Monitor -> Event Path Planner -> Discrete Event Controller
      -> hybrid force-velocity controller -> plant

The Process Monitor sees the sensed pose and support forces only; the planner replans from
the recognised formation whenever an event off the plan occurs; the Discrete Event
Controller issues the command synthesised from the demonstrations for the next planned
event. A ground-truth labeller scores the run from outside the diagram (nothing in the loop
reads it). The run's settings are in :mod:`hds_pbd.station.scenario`, its perturbations in
:mod:`hds_pbd.station.perturbations` (both re-exported here).

:func:`execute` runs one trial and returns an :class:`ExecutionResult`: success (the goal
formation recognised and held ``goal_hold_s``, and the true pose seated) or failure with
its reason (a run ends through ``Simulator.set_monitor``: at each outcome check the
monitor records the timeline and, once the run has an outcome, returns
``EventStatus.ReachedTermination`` with the reason), the event log, the execution time,
the number of replans and the wall time spent in the monitor, the planner and the
controllers. :func:`run_trial` is the same for
one :class:`TrialSpec` (or the picklable dict of a Monte Carlo trial).
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hds_pbd.contact.monitor_api import MONITOR_KINDS
from hds_pbd.errors import InputError
from hds_pbd.learning import (
    Learned,
    _cached_demonstrations,
    _cached_learned,
    _merged,
    learn_from_recordings,
    make_planner,
    most_frequent_path,
    without_loops,
)
from hds_pbd.planner import NoPathError, Planner
from hds_pbd.recording import POSE_COLUMNS, SPINDLE_LOAD_CELLS, force_columns
from hds_pbd.safeio import atomic_write
from hds_pbd.station.meshcat import meshcat_allowed, save_meshcat_recording, start_meshcat_recording
from hds_pbd.tolerances import COST_SLACK, TIME_SLACK_S

if TYPE_CHECKING:
    from pydrake.geometry import Meshcat

    from hds_pbd.contact.formations import FormationCatalogue
    from hds_pbd.contact.monitor_api import ContactMonitor
    from hds_pbd.station.perturbations import Perturbation
    from hds_pbd.station.scenario import RunConfig, Scenario

__all__ = [
    "EXECUTION_SCENARIOS",  # noqa: F822 (loaded on first use, by __getattr__)
    "Scenario",  # noqa: F822
    "ExecutionResult",
    "Learned",
    "TrialSpec",
    "MakeExecutionDiagram",  # noqa: F822 (loaded on first use, by __getattr__)
    "Perturbation",  # noqa: F822
    "PerturbationDistribution",  # noqa: F822 (loaded on first use, by __getattr__)
    "execute",
    "load_scenario",  # noqa: F822
    "load_perturbation_distribution",  # noqa: F822
    "learn_from_recordings",
    "perturbation_file",  # noqa: F822
    "make_planner",
    "meshcat_allowed",
    "most_frequent_path",
    "run_trial",
    "sample_perturbation",  # noqa: F822
    "save_meshcat_recording",
    "task_directory",
    "task_overrides",
    "start_meshcat_recording",
    "without_loops",
    "write_run_logs",
]


_PERTURBATION_NAMES = (
    "Perturbation",
    "PerturbationDistribution",
    "load_perturbation_distribution",
    "perturbation_file",
    "sample_perturbation",
)


def __getattr__(name: str) -> Any:
    # The station's Drake names (and the scenario's, whose perturbations are Drake's
    # distributions), loaded on first use so that importing this module (the command line
    # does at start-up) imports no pydrake.
    if name in ("ExecutionHandles", "MakeExecutionDiagram", "SensorFault"):
        from hds_pbd.station import execution

        return getattr(execution, name)
    if name in _PERTURBATION_NAMES:
        from hds_pbd.station import perturbations

        return getattr(perturbations, name)
    if name in ("EXECUTION_SCENARIOS", "Scenario", "load_scenario"):
        from hds_pbd.station import scenario

        return getattr(scenario, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dc.dataclass
class ExecutionResult:
    """The outcome of one run.

    Attributes
    ----------
    success : bool
        The goal formation was recognised and held ``goal_hold_s`` and the true state is
        seated.
    reason : str
        The message of the ``EventStatus.ReachedTermination`` with which the
        Simulator's monitor ended the run (or of the fault that did): ``"seated"``, or why
        it failed: ``"time limit"``, ``"stuck in <formation>"``,
        ``"no progress (<formations visited>)"``, ``"no way back to <start> (...)"``
        (a restart that did not get home within ``stuck_s``),
        ``"excessive force"``, ``"no plan from <formation>"``, ``"sensor fault"``,
        ``"simulation fault: ..."``, ``"false goal"`` (recognised seated, truth not).
    execution_time : float
        Simulated time to enter the goal (or to the failure), s.
    events : int
        Events the monitor recognised.
    replans : int
        Plans made after an event off the plan.
    compute_time : float
        Wall time in the monitor, planner, Discrete Event Controller and hybrid
        controller (and the support localiser), s.
    wall_time : float
        Wall time of the whole run, s.
    path : str
        The plan at the start, e.g. ``"2-62-20-1"``.
    realised_path : str
        The recognised formations in order.
    truth_path : str
        The ground-truth formations in order (scoring).
    max_force : float
        Largest sensed support force, N.
    event_log : list of EventRow
        One row per recognised event.
    timeline : pandas.DataFrame
        t, formation, truth, x, y, theta, delta, fl_x, fl_y, fr_x, fr_y every ``check_s``.
    compute : dict
        Wall time per block, s.
    support_offset : list of float or None
        The support localiser's final estimate of the supports' offset (Δx, Δy, m), or
        ``None`` without a localiser.
    restarts : int
        How often the robot went back to its start to try again (``restart_s``).
    monitor_agreement : float
        Fraction of the timeline's checks at which the recognised formation was the true
        one (:func:`monitor_agreement`; NaN without checks): how well the Process Monitor
        read the run's own sensors. Scoring only: no block of the loop reads it.
    """

    success: bool
    reason: str
    execution_time: float
    events: int
    replans: int
    compute_time: float
    wall_time: float
    path: str
    realised_path: str
    truth_path: str
    max_force: float
    event_log: list
    timeline: Any
    compute: dict
    support_offset: list | None = None
    restarts: int = 0
    monitor_agreement: float = math.nan

    def summary(self) -> dict[str, Any]:
        """JSON-ready fields (the log as rows of time, from, to, label; no timeline)."""
        out = {
            f.name: getattr(self, f.name)
            for f in dc.fields(self)
            if f.name not in ("event_log", "timeline", "compute")
        }
        out["compute"] = dict(self.compute)
        out["event_log"] = [
            {"t": r.time, "from": r.source, "to": r.target, "label": r.label}
            for r in self.event_log
        ]
        return out


def execute(
    planner: Planner,
    commands: Mapping[tuple[str, str], Any],
    scenario: Scenario | None = None,
    *,
    perturbation: Perturbation | None = None,
    catalogue: FormationCatalogue | None = None,
    meshcat: Meshcat | None = None,
    monitor: ContactMonitor | None = None,
    progress: Callable[[float, str], None] | None = None,
    contact_gaps: Mapping[tuple[str, str], float] | None = None,
    task: str | Path | None = None,
) -> ExecutionResult:
    """Run the closed loop once, to success or failure; never raises on a failed run.

    Parameters
    ----------
    planner
        The disposition's :class:`~hds_pbd.planner.Planner`.
    commands
        Per-event commands.
    scenario
        The run's settings (default :func:`load_scenario` ()).
    perturbation
        The task's uncertainties (default none).
    monitor
        The Process Monitor's algorithm (default from ``scenario``).
    progress
        Called with (simulated time s, formation label) about once a simulated second.
    contact_gaps
        The demonstrations' contact gaps for the support localiser (:attr:`Learned.gaps`).
    task
        A built task's directory (``hds-pbd task build``) instead of the spindle: the
        station of :func:`~hds_pbd.station.execution.MakeExecutionDiagram` with ``task``;
        the monitor (default: the scenario's kind on the task, as the station makes it) reads
        one force per load cell, and the timeline and the event log name them as its recordings do
        (``f_<cell>_x``, ``f_<cell>_y``).
    """
    import pandas as pd
    from pydrake.systems.analysis import Simulator, SimulatorStatus

    from hds_pbd.contact.formations import load_spindle_catalogue
    from hds_pbd.station.execution import MakeExecutionDiagram
    from hds_pbd.station.scenario import load_scenario

    scenario = scenario or load_scenario()
    station = None
    cells: tuple[str, ...] = SPINDLE_LOAD_CELLS
    if task is not None:
        from hds_pbd.station.task_station import load_task_station

        station = load_task_station(task)
        cells = station.load_cells
        catalogue = catalogue or station.catalogue
    catalogue = catalogue or load_spindle_catalogue()
    labels = {f.id: f.label for f in catalogue.formations}
    wall0 = time.perf_counter()
    diagram, h = MakeExecutionDiagram(
        scenario,
        planner,
        commands,
        perturbation=perturbation,
        catalogue=catalogue,
        meshcat=meshcat,
        monitor=monitor,
        contact_gaps=contact_gaps,
        task=station,
    )
    sim = Simulator(diagram)
    root = sim.get_context()
    watch = _RunWatch(diagram, h, planner, scenario.run, labels, progress, cells)
    sim.set_monitor(watch)
    pc = h.planner.GetMyContextFromRoot(root)
    mc = h.monitor.GetMyContextFromRoot(root)
    reason = "time limit"
    initial_plan = ""
    try:
        sim.Initialize()
        initial_plan = "-".join(h.planner.GetOutputPort("event_path").Eval(pc))
        if not initial_plan:
            reason = f"no plan from {h.monitor.GetOutputPort('formation').Eval(mc)}"
        watch.home = h.monitor.GetOutputPort("formation").Eval(mc)
        t = 0.0
        while initial_plan:
            # Each check time in turn; the monitor ends the run (ReachedTermination).
            t = min(t + scenario.run.check_s, scenario.run.time_limit_s)
            watch.check_at = t
            status = sim.AdvanceTo(t)
            if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                reason = status.message()
                break
            if t >= scenario.run.time_limit_s:
                raise RuntimeError(f"the run's monitor did not act at t = {t} s")
    except Exception as exc:  # a fault of the simulation ends the run, never the caller
        reason = f"simulation fault: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
    rows, max_force, t_goal = watch.rows, watch.max_force, watch.t_goal
    success = reason == "seated"
    t_end = rows[-1][0] if rows else 0.0
    timeline = pd.DataFrame(
        rows,
        columns=["t", "formation", "truth", *POSE_COLUMNS, *force_columns(cells)],
    )
    ctrl = h.robot.GetSubsystemByName("controller")
    compute = {
        "monitor": h.monitor.compute_time_s,
        "planner": h.planner.compute_time_s,
        "dec": h.dec.compute_time_s,
        "controller": ctrl.compute_time_s,
    }
    support_offset = None
    if h.localiser is not None:
        compute["localiser"] = h.localiser.compute_time_s
        support_offset = [
            float(v) for v in h.localiser.estimate(h.localiser.GetMyContextFromRoot(root)).offset
        ]
    try:
        log = list(h.logger.GetOutputPort("events").Eval(h.logger.GetMyContextFromRoot(root)))
    except Exception:
        log = []
    replans = int(h.planner.GetOutputPort("replans").Eval(pc)[0]) if initial_plan else 0
    restarts = int(h.planner.GetOutputPort("restarts").Eval(pc)[0]) if initial_plan else 0
    return ExecutionResult(
        success=success,
        reason=reason,
        execution_time=float(t_goal if success else t_end),
        events=len(log),
        replans=replans,
        compute_time=float(sum(compute.values())),
        wall_time=time.perf_counter() - wall0,
        path=initial_plan,
        realised_path="-".join(_merged(timeline["formation"].tolist())) if rows else "",
        truth_path="-".join(_merged(timeline["truth"].tolist())) if rows else "",
        max_force=max_force,
        event_log=log,
        timeline=timeline,
        compute=compute,
        support_offset=support_offset,
        restarts=restarts,
        monitor_agreement=monitor_agreement(timeline),
    )


def monitor_agreement(timeline: Any) -> float:
    """Fraction of a run's checks at which the recognised formation was the true one.

    Parameters
    ----------
    timeline
        A run's timeline (:attr:`ExecutionResult.timeline`): a table with the columns
        ``formation`` and ``truth``, one row per check.

    Returns
    -------
    float
        In [0, 1]; NaN for a timeline without rows.
    """
    if len(timeline) == 0:
        return math.nan
    agree = np.asarray(timeline["formation"], dtype=str) == np.asarray(timeline["truth"], dtype=str)
    return float(np.mean(agree))


class _RunWatch:
    """The Simulator's monitor of one run: at each outcome check time it records the
    timeline's row and, once the run has an outcome, ends it with
    ``EventStatus.ReachedTermination(diagram, reason)``.

    The run advances the simulator to each check time in turn (``check_s`` apart) and sets
    :attr:`check_at` before; the monitor, called at the end of every step, acts at the
    step that ends there only. Its bookkeeping (the formations visited, progress, restarts,
    the largest force) is the run's, outside the diagram: scoring and stopping, which no
    block of the loop reads.
    """

    def __init__(
        self,
        diagram: Any,
        handles: Any,
        planner: Planner,
        run: RunConfig,
        labels: Mapping[str, str],
        progress: Callable[[float, str], None] | None,
        load_cells: tuple[str, ...] = SPINDLE_LOAD_CELLS,
    ) -> None:
        self.diagram, self.h, self.planner, self.run = diagram, handles, planner, run
        self.force_ports = [f"sensors.{cell}_force" for cell in load_cells]
        self.labels, self.progress = labels, progress
        self.check_at: float | None = None
        self.rows: list[tuple] = []
        self.max_force = 0.0
        self.t_goal = math.nan
        self.home: str | None = None
        self._last_change, self._last_form = 0.0, None
        self._best_cost, self._last_progress = math.inf, 0.0
        self._visited: list[str] = []
        self._restarts, self._homing = 0, False
        self._next_progress = 1.0
        self._to_go: dict[str, float] = {}
        from pydrake.systems.framework import EventStatus

        # Called after every simulator step: the status type is looked up once, here.
        self._status = EventStatus

    def _cost_to_go(self, state: str) -> float:
        # Progress is measured on the disposition's own costs: failure penalties raise
        # the plan's cost without the robot being any farther from the goal.
        if state not in self._to_go:
            try:
                self._to_go[state] = self.planner.plan(state).cost
            except (KeyError, NoPathError):
                self._to_go[state] = math.inf
        return self._to_go[state]

    def __call__(self, root: Any) -> Any:
        t = root.get_time()
        if self.check_at is None or t != self.check_at:
            return self._status.DidNothing()
        reason = self.check(root, t)
        if reason is None:
            return self._status.DidNothing()
        return self._status.ReachedTermination(self.diagram, reason)

    def check(self, root: Any, t: float) -> str | None:
        """Record the row at time ``t``; the reason the run ends there, if it does."""
        h, run, labels = self.h, self.run, self.labels
        rc = h.robot.GetMyContextFromRoot(root)
        mc = h.monitor.GetMyContextFromRoot(root)
        pc = h.planner.GetMyContextFromRoot(root)
        if h.pose_source is h.robot:
            pose = np.asarray(h.robot.GetOutputPort("sensors.spindle_pose").Eval(rc))
        else:
            source = h.pose_source
            pose = np.asarray(source.get_output_port().Eval(source.GetMyContextFromRoot(root)))
        forces = [np.asarray(h.robot.GetOutputPort(p).Eval(rc)) for p in self.force_ports]
        form = h.monitor.GetOutputPort("formation").Eval(mc)
        truth = h.truth.formation(
            h.robot.GetOutputPort("truth.spindle_pose").Eval(rc),
            h.robot.GetOutputPort("plant.contact_results").Eval(rc),
        )
        self.rows.append((t, form, truth, *pose, *(v for f in forces for v in f)))
        if not (np.all(np.isfinite(pose)) and all(np.all(np.isfinite(f)) for f in forces)):
            return "sensor fault"
        self.max_force = max(self.max_force, *(float(np.hypot(*f)) for f in forces))
        if self.max_force > run.max_force_n:
            return "excessive force"
        goal = self.planner.goal
        if form != self._last_form:
            self._last_form, self._last_change = form, t
            if form not in self._visited:
                self._visited.append(form)
            if form == goal:
                self.t_goal = t
        if form == goal:
            if t - self.t_goal >= run.goal_hold_s - TIME_SLACK_S:
                return "seated" if truth == goal else "false goal"
        elif not h.planner.GetOutputPort("event_path").Eval(pc):
            return f"no plan from {labels.get(form, form)}"
        elif t - self._last_change > run.stuck_s:
            return f"stuck in {labels.get(form, form)}"
        count = int(h.planner.GetOutputPort("restarts").Eval(pc)[0])
        if count != self._restarts:
            # Sent back to start again: progress counts afresh from the return home.
            self._restarts, self._homing, self._last_progress = count, True, t
            self._visited = [form]
        if self._homing and form == self.home:
            self._homing, self._best_cost, self._last_progress = False, self._cost_to_go(form), t
            self._visited = [form]
        cost = self._cost_to_go(form)
        seen = ", ".join(labels.get(f, f) for f in self._visited)
        if self._homing:
            if t - self._last_progress > run.stuck_s:
                return f"no way back to {labels.get(self.home, self.home)} ({seen})"
        elif cost < self._best_cost - COST_SLACK:
            self._best_cost, self._last_progress, self._visited = cost, t, [form]
        elif t - self._last_progress > run.stuck_s:
            return f"no progress ({seen})"
        if t >= run.time_limit_s:
            return "time limit"
        if self.progress is not None and t >= self._next_progress:
            self.progress(t, labels.get(form, form))
            self._next_progress += 1.0
        return None


@dc.dataclass(frozen=True)
class TrialSpec:
    """One trial of :func:`run_trial`, typed (a Monte Carlo task; picklable).

    Attributes
    ----------
    path_name : str
        The path's name in the results (a disposition's name, or ``copy``).
    trial, seed : int
        The trial's number and its perturbation and noise seed.
    disposition : str or None
        Whose weights plan the path (default: ``path_name``, or ``even`` with ``path``).
    path : str or None
        Follow only this state path (``"2-62-20-1"``), e.g. copying a demonstration.
    perturb : str or None
        A perturbation distribution file, or ``"default"`` (the bundled one), which
        replaces the scenario's perturbations; ``None``: the scenario's (the bundled
        scenarios have none: no perturbation).
    recordings : tuple of str or None
        Demonstration recordings (default: the bundled six).
    task : str or None
        The planner's task model (default: the spindle task), or a built task's directory
        (``hds-pbd task build``): the trial then runs that task's station, its monitor
        (unless ``config`` sets ``monitor``) and no support localiser; ``recordings``
        must then be the task's.
    scenario : str
        The execution scenario of the bundled ``execution.yaml``.
    config : tuple of (str, value) pairs
        Overrides of :class:`Scenario` fields, by field name alone (each is in one
        section: ``("time_limit_s", 20.0)`` sets ``run.time_limit_s``).
    demo_monitor : str or None
        The monitor that reads the demonstrations (default the scenario's, which runs in
        the loop).
    demos : str or None
        A demonstrations CSV to plan from instead of the state paths the monitor reads
        (the per-event commands still come from the recordings).
    log_dir : str or None
        Where ``events.csv`` and ``timeline.csv`` are written (default: nowhere).
    replay : bool
        With ``log_dir``: also a Meshcat replay, ``replay.html``, where
        ``DRAKE_ALLOW_NETWORK`` allows Meshcat's local server.
    """

    path_name: str = "even"
    trial: int = 0
    seed: int = 0
    disposition: str | None = None
    path: str | None = None
    perturb: str | None = None
    recordings: tuple[str, ...] | None = None
    task: str | None = None
    scenario: str = "default"
    config: tuple[tuple[str, Any], ...] = ()
    demo_monitor: str | None = None
    demos: str | None = None
    log_dir: str | None = None
    replay: bool = False

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any]) -> TrialSpec:
        """From the dict an experiment's runner passes (other keys, such as the
        experiment's own bookkeeping, are left out)."""
        recordings = spec.get("recordings")
        return cls(
            path_name=str(spec.get("path_name", spec.get("disposition", "even"))),
            trial=int(spec.get("trial", 0)),
            seed=int(spec.get("seed", 0)),
            disposition=spec.get("disposition"),
            path=spec.get("path"),
            perturb=spec.get("perturb"),
            recordings=tuple(recordings) if recordings else None,
            task=spec.get("task"),
            scenario=spec.get("scenario", "default"),
            config=tuple(dict(spec.get("config") or {}).items()),
            demo_monitor=spec.get("demo_monitor"),
            demos=spec.get("demos"),
            log_dir=spec.get("log_dir"),
            replay=bool(spec.get("replay")),
        )


def task_directory(task: str | Path | None) -> str | None:
    """``task`` when it names a built task's directory (``hds-pbd task build``), else
    ``None`` (a planner's task YAML, or the spindle's default)."""
    return str(task) if task is not None and Path(task).is_dir() else None


def task_overrides(task_dir: str | Path | None, monitor: str | None = None) -> dict[str, Any]:
    """The scenario overrides a run of a built task takes: its monitor (``monitor``, else
    the task's default, :func:`~hds_pbd.contact.task_contact.monitor_kind`), and the support
    localiser off (on the peg it changed neither the outcome, the time nor the monitor's
    agreement with the truth: ``docs/results/peg_in_hole.md``; a trial's ``config`` may
    turn it on); ``{}`` for the spindle (``task_dir`` ``None``).

    Raises
    ------
    InputError
        As :func:`~hds_pbd.contact.task_contact.monitor_kind` (a monitor the task does not
        have) and :func:`~hds_pbd.contact.task_contact.load_task_contact`.
    """
    if task_dir is None:
        return {}
    from hds_pbd.contact.task_contact import load_task_contact, monitor_kind

    return {"monitor": monitor_kind(monitor, load_task_contact(task_dir)), "localise": False}


def run_trial(spec: TrialSpec | Mapping[str, Any]) -> dict[str, Any]:
    """One trial; returns a JSON-ready row (a Monte Carlo task).

    Parameters
    ----------
    spec
        A :class:`TrialSpec`, or the picklable dict an experiment's runner passes
        (:meth:`TrialSpec.from_dict`).
    """
    from hds_pbd.station.perturbations import load_perturbation_distribution, sample_perturbation
    from hds_pbd.station.scenario import load_scenario

    if not isinstance(spec, TrialSpec):
        spec = TrialSpec.from_dict(spec)
    task_dir = task_directory(spec.task)
    config = {**task_overrides(task_dir, dict(spec.config).get("monitor")), **dict(spec.config)}
    scenario = load_scenario(spec.scenario, **config)
    demo_monitor = spec.demo_monitor or scenario.process_monitor.monitor
    if demo_monitor not in MONITOR_KINDS:
        raise InputError(
            f"unknown monitor (choose {', '.join(MONITOR_KINDS)})",
            field="demo_monitor",
            value=demo_monitor,
        )
    speed_scale = scenario.controller.speed_scale
    learned = _cached_learned(spec.recordings, spec.task, demo_monitor, speed_scale)
    if spec.demos:
        learned = dc.replace(
            learned, demonstrations=_cached_demonstrations(str(spec.demos), learned.task)
        )
    planner = make_planner(
        learned,
        str(spec.disposition or (spec.path_name if spec.path is None else "even")),
        exploration=scenario.planner.exploration,
        cost_model=scenario.planner.cost_model,
        path=spec.path,
    )
    # A perturbation file replaces the scenario's perturbations; without one, the scenario's.
    if spec.perturb:
        dist = load_perturbation_distribution(spec.perturb)
    else:
        dist = scenario.perturbations
    perturbation = sample_perturbation(dist, spec.seed)
    # A replay needs Meshcat's local server: under DRAKE_ALLOW_NETWORK=none there is none.
    replay = spec.replay and bool(spec.log_dir) and meshcat_allowed()
    meshcat = start_meshcat_recording() if replay else None
    result = execute(
        planner,
        learned.commands,
        scenario,
        perturbation=perturbation,
        meshcat=meshcat,
        contact_gaps=learned.gaps,
        task=task_dir,
    )
    row = {
        "path_name": spec.path_name,
        "trial": spec.trial,
        "seed": spec.seed,
        **{k: v for k, v in result.summary().items() if k not in ("event_log", "compute")},
        **{f"compute_{k}": v for k, v in result.compute.items()},
        "perturbation": perturbation.as_dict(),
    }
    if spec.log_dir:
        write_run_logs(result, spec.log_dir)
    if meshcat is not None:
        save_meshcat_recording(meshcat, Path(spec.log_dir) / "replay.html")
    return row


def write_run_logs(result: ExecutionResult, log_dir: str | Path) -> Path:
    """Write ``events.csv`` (the event log) and ``timeline.csv`` into ``log_dir``."""
    from hds_pbd.systems.event_log import write_event_log

    out = Path(log_dir)
    out.mkdir(parents=True, exist_ok=True)
    # The load cells as the timeline names their forces (f_<cell>_x; the spindle's fl_x).
    columns = [str(c) for c in getattr(result.timeline, "columns", ())]
    cells = tuple(c[2:-2] for c in columns if c.startswith("f_") and c.endswith("_x")) or None
    write_event_log(result.event_log, out / "events.csv", cells)
    with atomic_write(out / "timeline.csv", newline="") as f:
        result.timeline.to_csv(f, index=False, float_format="%.6g")
    return out
