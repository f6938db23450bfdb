"""A simulated human demonstrator of the spindle insertion, and its recordings.

The spindle moves free in the task plane (the ``free_spindle`` plant: x, y, θ joints driven
by a "hand", SAP's implicit PD toward a desired state), with hydroelastic contact at 1 ms
steps. A :class:`HumanHand` LeafSystem plays a *plan*: a list of :class:`Move` (blend to a
pose), :class:`Guarded` (move at a velocity until a support force or a compression is felt)
and :class:`Hold` segments. One plan is composed per demonstration from a head-insertion
strategy and a body-insertion strategy of seed 001's Table 1:

head
    ``direct-head`` (straight at the left rebate), ``guided`` (slide the spindle's back side
    along the right support's front-inner corner G until the head drops into the left
    rebate), ``delayed`` (press the head face on the left support's front-inner corner A,
    compress, slide it up onto the lip corner B in front of the rebate, seat the tail in the
    right rebate first, then let the head slide into its rebate last).
body
    ``push-forward`` (pivot about the head, pushing the tail forward past the right rebate
    onto its back corner I, then back into the rebate), ``creep-over`` (first body contact
    with the tail face on the right lip corner H, creep over it into the rebate),
    ``direct-body`` (swing the tail straight into the rebate, touching neither side).

``delayed`` seats the tail first, straight into the right rebate, so it combines with
``direct-body`` only (any other pair is refused).

Human-like inconsistency, seeded and reproducible (:class:`Style`): an overall speed factor
per demonstration, a small wiggle on free moves, hesitations (pauses) between segments, and
an occasional back-off and retry on making first contact.

Any built task (``hds-pbd task build``) is demonstrated the same way from a sketch of its
own (:func:`demonstrate` with ``task=DIR`` and ``waypoints=``): its free part
(:func:`~hds_pbd.demonstration.free_spindle.AddFreePart`), its start pose, its sensor
noise, its load cells and its formation catalogue for the truth.

A recording (:func:`demonstrate`) holds the sensed pose and support forces at the recording
rate (default 200 Hz: every 5th sensor sample of the 1 kHz sensors), the true velocities
``vx, vy, vtheta, vdelta``, the hand's commanded wrench ``hand_fx, hand_fy, hand_tz`` (the
actuation applied by the hand's PD), the plan segment ``segment``, and the ground-truth
formation ``truth`` from :class:`~hds_pbd.contact.labelling.FormationLabeller` (a support
counts as loaded when its true contact force exceeds 0.05 N) with what it was labelled from
(``truth_x, truth_y, truth_theta, truth_delta``, ``truth_loaded``; privileged, for
analysis only), so that :func:`relabel` can refresh the truth without re-simulating.

The parts live in :mod:`hds_pbd.demonstration` (the plans, the hand, the signatures, the
free-spindle diagram and the recording writer); their names stay importable from here.
"""

from __future__ import annotations

import dataclasses as dc
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hds_pbd.demonstration.hand import make_hand_system
from hds_pbd.demonstration.plans import (
    BODY_STRATEGIES,
    HEAD_STRATEGIES,
    Guarded,
    Hold,
    Move,
    Segment,
    Strategy,
    Style,
    _count_retries,
    _expand,
    _plan_duration,
    draw_style,
    parse_strategy,
)
from hds_pbd.demonstration.signatures import head_in_rebate, strategy_signature, truth_signature
from hds_pbd.demonstration.task_setting import TaskSetting, load_task_setting
from hds_pbd.demonstration.waypoints import (
    Sketch,
    check_fixtures,
    load_waypoints,
    plan_demonstration,
)
from hds_pbd.demonstration.writer import (
    LOADED_COLUMN,
    LOADED_FORCE,
    TASK_NAME,
    TRUE_POSE_COLUMNS,
    relabel,
)
from hds_pbd.errors import InputError
from hds_pbd.recording import Recording
from hds_pbd.tolerances import SENSOR_PERIOD_S, TIME_SLACK_S, WHOLE_RATIO_TOL

__all__ = [
    "BODY_STRATEGIES",
    "DEFAULT_RECORD_PERIOD",
    "HEAD_STRATEGIES",
    "LOADED_COLUMN",
    "LOADED_FORCE",
    "TASK_NAME",
    "TRUE_POSE_COLUMNS",
    "Guarded",
    "Hold",
    "Move",
    "Strategy",
    "Style",
    "add_demonstrate_parser",  # noqa: F822 (forwarded by __getattr__)
    "default_demonstrations_dir",
    "demonstrate",
    "draw_style",
    "head_in_rebate",
    "load_default_demonstrations",
    "parse_strategy",
    "plan_demonstration",
    "relabel",
    "run_demonstrate_command",  # noqa: F822 (forwarded by __getattr__)
    "strategy_signature",
    "summary_text",
    "truth_signature",
]


DEFAULT_RECORD_PERIOD = 0.005
"""Recording period, s (200 Hz: every 5th sample of the 1 kHz sensors)."""


@dc.dataclass(frozen=True)
class _Run:
    """Raw 1 kHz logs of one simulated demonstration (each row one sensor sample)."""

    times: np.ndarray  # (n,)
    poses: np.ndarray  # (n, 4) sensed
    forces: np.ndarray  # (n, 2 n_cells) sensed
    true_poses: np.ndarray  # (n, 4)
    true_forces: np.ndarray  # (n, 2 n_cells)
    velocities: np.ndarray  # (n, 4)
    wrench: np.ndarray  # (n, 3)
    segment: np.ndarray  # (n,)
    wall_s: float


def _simulate(
    plan: Sequence[Segment],
    style: Style,
    *,
    duration: float,
    noise: dict[str, Any] | None,
    seed: int,
    progress: Callable[[str], None] | None = None,
    setting: TaskSetting | None = None,
) -> _Run:
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from hds_pbd.demonstration.free_spindle import AddFreePart, AddFreeSpindle
    from hds_pbd.plant import load_plant_scenario
    from hds_pbd.plant.dimensions import DIMENSIONS

    scenario = load_plant_scenario("free_spindle")
    scenario.sensors.seed = int(seed)
    if noise:
        if "pose_std" in noise:
            scenario.sensors.pose_std = [float(v) for v in noise["pose_std"]]
        if "force_std" in noise:
            scenario.sensors.force_std = float(noise["force_std"])
    start = DIMENSIONS.start_pose if setting is None else setting.start
    scenario.initial_pose = list(start)
    scenario.validate()
    period = scenario.sensors.period

    builder = DiagramBuilder()
    if setting is None:
        free, cells = AddFreeSpindle(scenario, builder), ("left", "right")
    else:
        free, cells = AddFreePart(scenario, builder, setting.plant), setting.load_cells
    plant = free.plant
    hand = builder.AddNamedSystem(
        "human_hand",
        make_hand_system(plan, style, np.asarray(start), period=0.005, load_cells=cells),
    )
    builder.Connect(
        free.pose_sensor.GetOutputPort("spindle_pose"), hand.GetInputPort("spindle_pose")
    )
    for cell in cells:
        builder.Connect(
            free.force_sensor.GetOutputPort(f"{cell}_force"), hand.GetInputPort(f"{cell}_force")
        )
    builder.Connect(
        hand.GetOutputPort("desired_state"), plant.get_desired_state_input_port(free.hand)
    )
    logged = {**free.logged_ports(), "segment": hand.GetOutputPort("segment")}
    logs = {name: LogVectorOutput(port, builder, period) for name, port in logged.items()}
    diagram = builder.Build()
    diagram.set_name("human_demonstration")
    simulator = Simulator(diagram)
    simulator.Initialize()
    wall0 = time.perf_counter()
    hand_context = hand.GetMyContextFromRoot(simulator.get_context())
    t, reported = 0.0, 0.0
    # Until the plan is done (its last segment is a hold) or the longest it can take.
    while t < duration - TIME_SLACK_S:
        t = min(duration, t + 0.25)
        simulator.AdvanceTo(t)
        if progress is not None and t - reported >= 1.0 - TIME_SLACK_S:
            reported = t
            progress(f"simulated {t:.0f} s (at most {duration:.0f} s)")
        if hand_context.get_discrete_state(0).value()[0] >= len(plan):
            break
    wall = time.perf_counter() - wall0
    context = simulator.get_context()
    data = {k: v.FindLog(context) for k, v in logs.items()}
    times = data["pose"].sample_times()
    samples = free.session_samples(times, {k: v.data().T for k, v in data.items()})
    return _Run(
        **{f.name: getattr(samples, f.name) for f in dc.fields(samples)},
        segment=data["segment"].data()[0],
        wall_s=wall,
    )


def _stderr_progress(text: str) -> None:
    print(f"hds-pbd demonstrate: {text}", file=sys.stderr, flush=True)


def demonstrate(
    strategy: str | Strategy | None = None,
    seed: int = 0,
    noise: dict[str, Any] | None = None,
    *,
    waypoints: str | Path | Sketch | None = None,
    record_period: float = DEFAULT_RECORD_PERIOD,
    style: Style | None = None,
    progress: Callable[[str], None] | None = None,
    task: str | Path | None = None,
) -> Recording:
    """Simulate one human demonstration and record it.

    Parameters
    ----------
    strategy
        ``"head=NAME,body=NAME"`` (see :data:`HEAD_STRATEGIES`, :data:`BODY_STRATEGIES`)
        or a :class:`Strategy`: its shipped sketch
        (:func:`~hds_pbd.demonstration.waypoints.strategy_sketch`) is played.
    seed
        Seeds the style (speed, wiggles, hesitations, retries) and the sensor noise.
    noise
        ``{"pose_std": [x m, y m, θ rad, δ m], "force_std": N}``, either key optional;
        default: the ``free_spindle`` plant scenario's sensor noise (with ``task``, the
        task model's ``sensors``).
    record_period
        Recording period, s: a multiple of the 1 ms sensor period (default 5 ms, 200 Hz).
    waypoints
        Instead of ``strategy``: a sketch of the person's own
        (:mod:`hds_pbd.demonstration.waypoints`), a file or a :class:`Sketch`, of the spindle
        task, or of ``task``'s.
    task
        A task directory (``hds-pbd task build``): its free part, start pose, sensor noise,
        load cells and catalogue; it takes a sketch (``waypoints``), not a ``strategy``.
        ``None``: the bundled spindle (its shipped plant files and catalogue).
    style
        Overrides the seeded style (for tests).
    progress
        Called with a status line after each simulated second.

    Returns
    -------
    Recording
        Columns t, x, y, theta, delta, fl_x, fl_y, fr_x, fr_y (sensed; with ``task``,
        ``f_<cell>_x, f_<cell>_y`` per load cell, see
        :func:`hds_pbd.recording.force_columns`), truth, then vx, vy
        (m/s), vtheta (rad/s), vdelta (m/s) (true), hand_fx, hand_fy (N), hand_tz (N·m)
        (the hand's applied actuation), segment (plan segment index). The header names
        task, strategy, seed, noise, style, dimensions, periods, the plan and whether it
        ended seated, and the wall time; with ``task``, the header names its load cells
        (``load_cells``) and holds ``task_model`` (directory, start and goal poses) in place
        of the spindle's ``dimensions``.

    Raises
    ------
    InputError
        On an unknown strategy, neither or both of ``strategy`` and ``waypoints``, a
        strategy with ``task``, a sketch of another task than the one demonstrated, a push
        on a fixture without a load cell, a directory that is no built task, or a bad
        ``noise`` or ``record_period``.
    """
    if (strategy is None) == (waypoints is None):
        raise InputError("give a strategy or a sketch (waypoints), not both", field="strategy")
    setting = None if task is None else load_task_setting(task)
    task_name = TASK_NAME if setting is None else setting.name
    if waypoints is not None:
        sketch = waypoints if isinstance(waypoints, Sketch) else load_waypoints(waypoints)
        if sketch.task != task_name:
            where = (
                f"the bundled {TASK_NAME} task is demonstrated (give --task DIR of the "
                f"{sketch.task} task's build)"
                if setting is None
                else f"{setting.directory} is the {task_name} task's build"
            )
            raise InputError(
                f"the sketch is of task {sketch.task!r}: {where}",
                source=sketch.source or None,
                field="task",
                value=sketch.task,
            )
        check_fixtures(sketch, _load_cells() if setting is None else setting.load_cells)
        nominal, name = list(sketch.segments), sketch.strategy
    elif setting is not None:
        raise InputError(
            f"a strategy names one of the spindle's shipped sketches: demonstrate the "
            f"{setting.name} task with a sketch of it (waypoints)",
            field="strategy",
            value=str(strategy),
        )
    else:
        strat = parse_strategy(strategy) if isinstance(strategy, str) else strategy
        parse_strategy(strat.text())
        nominal, name = plan_demonstration(strat), strat.text()
    noise = _check_noise(noise)
    if setting is not None:
        noise = {**setting.noise, **(noise or {})}
    ratio = record_period / SENSOR_PERIOD_S
    if not (math.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < WHOLE_RATIO_TOL):
        raise InputError(
            "must be a whole multiple of the 1 ms sensor period",
            field="record_period",
            value=record_period,
        )
    step = int(round(ratio))
    style = style if style is not None else draw_style(seed, len(nominal))
    plan = _expand(nominal, style)
    duration = _plan_duration(plan, style.speed)
    run = _simulate(
        plan, style, duration=duration, noise=noise, seed=seed, progress=progress, setting=setting
    )
    return _to_recording(run, name, seed, noise, style, plan, step, setting)


def _load_cells() -> tuple[str, ...]:
    """The spindle task's fixtures on load cells, in the task model's order."""
    from hds_pbd.task_model import bundled_task_model_path, load_task_model

    task = load_task_model(bundled_task_model_path(TASK_NAME))
    return tuple(f.name for f in task.fixtures if f.load_cell)


def _check_noise(noise: Any) -> dict[str, Any] | None:
    if noise is None:
        return None
    if not isinstance(noise, dict) or not set(noise) <= {"pose_std", "force_std"}:
        raise InputError("noise must be a mapping with pose_std and/or force_std", value=noise)
    out: dict[str, Any] = {}
    if "pose_std" in noise:
        ps = [float(v) for v in noise["pose_std"]]
        if len(ps) != 4 or not all(math.isfinite(v) and v >= 0 for v in ps):
            raise InputError("needs 4 finite values >= 0", field="pose_std", value=ps)
        out["pose_std"] = ps
    if "force_std" in noise:
        fs = float(noise["force_std"])
        if not (math.isfinite(fs) and fs >= 0):
            raise InputError("must be finite and >= 0", field="force_std", value=fs)
        out["force_std"] = fs
    return out


def _to_recording(
    run: _Run,
    strategy: str,
    seed: int,
    noise: dict[str, Any] | None,
    style: Style,
    plan: Sequence[Segment],
    step: int,
    setting: TaskSetting | None = None,
) -> Recording:
    from hds_pbd.demonstration.writer import SessionSamples, session_recording
    from hds_pbd.plant import load_plant_scenario

    idx = np.arange(0, len(run.times), step)
    sensors = load_plant_scenario("free_spindle").sensors
    used_noise = {
        "pose_std": list((noise or {}).get("pose_std", sensors.pose_std)),
        "force_std": float((noise or {}).get("force_std", sensors.force_std)),
    }
    samples = SessionSamples(
        times=run.times[idx],
        poses=run.poses[idx],
        forces=run.forces[idx],
        true_poses=run.true_poses[idx],
        true_forces=run.true_forces[idx],
        velocities=run.velocities[idx],
        wrench=run.wrench[idx],
    )
    lead = {
        "task": TASK_NAME if setting is None else setting.name,
        "source": "hds_pbd.demonstrator (simulated human, free_spindle plant, hydroelastic)",
        "strategy": strategy,
        "seed": int(seed),
        "noise": used_noise,
        "sensor_period_s": SENSOR_PERIOD_S,
        "record_period_s": SENSOR_PERIOD_S * step,
        "time_step_s": SENSOR_PERIOD_S,
    }
    style_header = {
        "speed": style.speed,
        "wiggle": list(style.wiggle),
        "hesitations_s": round(float(sum(style.hesitations)), 3),
        "retries": _count_retries(plan),
    }
    return session_recording(
        samples,
        lead=lead,
        middle={"style": style_header},
        after_truth={"segments": len(plan)},
        wall_s=run.wall_s,
        columns={"segment": [str(int(v)) for v in run.segment[idx]]},
        units={},
        contact=None if setting is None else setting.contact,
        task_header=None if setting is None else setting.header,
    )


def default_demonstrations_dir() -> Path:
    """The package directory of the shipped default demonstrations."""
    return Path(__file__).resolve().parent / "data" / "demonstrations"


def load_default_demonstrations() -> list[Recording]:
    """The shipped default set of six demonstrations, in the order of its ``index.json``."""
    import json

    d = default_demonstrations_dir()
    index = json.loads((d / "index.json").read_text(encoding="utf-8"))
    from hds_pbd.recording import load_recording

    return [load_recording(d / entry["file"]) for entry in index]


def summary_text(rec: Recording, path: str | Path | None = None) -> str:
    """A few lines about a demonstration: strategy, duration, truth path, seated."""
    from hds_pbd.metrics import state_path

    h = rec.header
    seated = f"seated {'yes' if h.get('seated') else 'NO'}"
    spindle = h.get("task", TASK_NAME) == TASK_NAME and "load_cells" not in h
    if spindle:
        head, body = truth_signature(rec)
        seated += f"; signature head={head},body={body}"
    lines = [
        ("" if spindle else f"task {h.get('task')}  ")
        + f"strategy {h.get('strategy')}  seed {h.get('seed')}  "
        f"{rec.times[-1]:.2f} s simulated in {h.get('wall_s')} s wall  "
        f"{len(rec)} samples at {1.0 / h.get('record_period_s', 0.005):g} Hz",
        f"truth path {'-'.join(state_path(rec.truth or []))}",
        seated,
    ]
    if path is not None:
        lines.append(f"wrote {path}")
    return "\n".join(lines)


def __getattr__(name: str) -> Any:
    # The ``demonstrate`` command's old names, forwarded to hds_pbd.cli.demonstrate on first
    # use (the command line sits above this module).
    if name in ("add_demonstrate_parser", "run_demonstrate_command"):
        from hds_pbd.cli.demonstrate import add_demonstrate_parser, run_demonstrate_command

        forwarded = (add_demonstrate_parser, run_demonstrate_command)
        return {f.__name__: f for f in forwarded}[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
