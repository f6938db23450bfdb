"""Teleoperation: a person demonstrates the spindle insertion, or any built task, in
Meshcat, recorded like ``hds-pbd demonstrate``.

The plant is the demonstrator's (``free_spindle``: the spindle on x, y, θ joints driven by
a "hand", SAP's implicit PD toward a desired state, hydroelastic contact at 1 ms). Instead
of a plan, the hand follows a *set-point* that an input device moves:
:class:`TeleopCommandSource` polls the device every ``poll_period`` (default 20 ms, 50 Hz)
in a periodic unrestricted update and integrates its commands into the set-point.

Commands (:class:`TeleopCommand`) are a *velocity* (m/s, m/s, rad/s, held until the next
command) and one-shot *steps* (m, m, rad). Steps queue up (at most
:attr:`TeleopLimits.max_queue`) and are paid out within the speed limits, so that a burst
of key presses moves the set-point smoothly instead of making it jump. The set-point never
runs more than :attr:`TeleopLimits.lead` ahead of the measured pose (a leash: pushing on a
blocked spindle presses with at most kp × lead, 16 N at the default gains) and stays in a
workspace box.

The hand has no δ command: the spindle compresses when it is pushed against a support,
as in the demonstrator (push the head into the left rebate along the spindle's axis).

Devices
-------
:class:`MeshcatKeyboard`
    Meshcat buttons bound to keys (``Meshcat.AddButton(name, keycode)``: a key press clicks
    the button; the page listens to the window's ``keydown`` events without filtering
    auto-repeats, so a held key clicks at the keyboard's auto-repeat rate). Each click is
    one step of the set-point (click into the Meshcat window first, so that it has the
    keyboard):

    ========================  =====================================================
    key                       step
    ========================  =====================================================
    ``→`` or ``D``            +x (to the right support)
    ``←`` or ``A``            −x (to the left support)
    ``↑`` or ``W``            +y (into the supports, away from the viewer)
    ``↓`` or ``S``            −y (out, toward the viewer)
    ``Q`` / ``E``             +θ (counter-clockwise seen from above) / −θ
    ``=`` / ``-``             larger / smaller step (the "step, mm" slider)
    ``Enter``                 finish the session
    ========================  =====================================================

    One click moves the set-point by the slider's step (default 1 mm; θ: 0.01 rad per mm
    of step); a held key repeats (typically 25-33 times a second after a short delay), so
    holding ``→`` moves at about 30 mm/s, capped at :attr:`TeleopLimits.max_speed`.
:class:`MeshcatGamepad`
    ``Meshcat.GetGamepad()`` (standard mapping): left stick x, y → ẋ, ẏ (stick up is +y),
    right stick x → θ̇ (right is clockwise, −θ), full deflection at the full-scale speeds,
    dead band 0.1; the D-pad steps x, y by 1 mm, the bumpers (LB / RB) step θ by ±0.01 rad;
    Start (button 9) finishes. The browser sees a gamepad only after a button press in the
    Meshcat window.
:class:`ScriptedInput`
    A list of (t, command) steps, from code or from a YAML file
    (:func:`load_teleop_script`), for tests and reproducible sessions.

A session (:func:`run_teleop`) runs in real time for a person (interactive devices) and as
fast as it can for a script, and ends on the finish key or button, when the spindle has
been seated (ground truth, :class:`~hds_pbd.systems.GroundTruthFormation`) for
``seated_hold`` s, or at the time limit. Its recording has the columns of a
:func:`hds_pbd.demonstrator.demonstrate` recording (sensed pose and forces, truth, true
velocities, the hand's wrench, the true pose and loaded supports the truth was labelled
from) except ``segment``, plus the set-point ``cmd_x, cmd_y, cmd_theta`` (m, m, rad) and
its rate ``cmd_vx, cmd_vy, cmd_vtheta``; the header has ``"strategy": "teleoperation"``
and the ``device``.

Any built task
--------------
With ``task=DIR`` (a directory ``hds-pbd task build`` wrote; ``--task DIR`` of
``scripts/teleoperate.py``) the session is on that task's free part, read once by
:func:`~hds_pbd.demonstration.task_setting.load_task_setting` as ``hds-pbd demonstrate
--task DIR`` reads it: the part at the model's start pose, the model's sensor noise (the
scenario's hand, physics and seed), its load cells, and the truth labelled with its
catalogue, so that "seated" is its goal formation. The set-point's limits come from the
task (:func:`task_limits`): the leash a quarter of the part's width in the plane (the peg:
5 mm, pressing with about 10 N) and in θ the lead whose torque makes that force at the
part's radius (the peg: 0.0063 rad); the workspace box the task's region, its open sides
closed one part diameter beyond the fixtures. The recording has the format of ``hds-pbd
demonstrate --task DIR`` (``f_<cell>_x, f_<cell>_y`` columns, ``load_cells`` and
``task_model`` in the header) with the set-point columns in place of ``segment``, so that
``hds-pbd monitor`` and ``hds-pbd learn`` read it with ``--task DIR``. The spindle's
sessions are as before (their limits :class:`TeleopLimits`' defaults).

The devices and the command source live in :mod:`hds_pbd.demonstration` (``devices``,
``command_source``), the free-spindle diagram and the recording writer beside them; their
names stay importable from here.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    EventStatus,
)
from pydrake.systems.primitives import LogVectorOutput

from hds_pbd.contact.formations import SEATED_ID
from hds_pbd.demonstration.command_source import (
    DEFAULT_POLL_PERIOD,
    SetpointMarker,
    TeleopCommandSource,
)
from hds_pbd.demonstration.devices import (
    GAMEPAD_MAP,
    KEY_MAP,
    STEP_SLIDER,
    InputDevice,
    MeshcatGamepad,
    MeshcatKeyboard,
    ScriptedInput,
    ScriptStep,
    TeleopCommand,
    TeleopLimits,
    load_teleop_script,
    parse_teleop_script,
    task_limits,
)
from hds_pbd.demonstration.task_setting import TaskSetting, load_task_setting
from hds_pbd.demonstration.writer import LOADED_FORCE, TASK_NAME
from hds_pbd.demonstrator import DEFAULT_RECORD_PERIOD
from hds_pbd.plant.config import PlantScenario, load_plant_scenario
from hds_pbd.recording import Recording
from hds_pbd.tolerances import TIME_SLACK_S, WHOLE_RATIO_TOL

__all__ = [
    "DEFAULT_POLL_PERIOD",
    "GAMEPAD_MAP",
    "KEY_MAP",
    "STEP_SLIDER",
    "InputDevice",
    "MeshcatGamepad",
    "MeshcatKeyboard",
    "MakeTeleopDiagram",
    "ScriptStep",
    "ScriptedInput",
    "TeleopCommand",
    "TeleopCommandSource",
    "TeleopLimits",
    "TeleopSession",
    "load_teleop_script",
    "parse_teleop_script",
    "run_teleop",
    "session_text",
    "task_limits",
]


def _scenario(scenario: PlantScenario | str, setting: TaskSetting | None = None) -> PlantScenario:
    """The session's plant scenario; with a task, a copy with its start pose and noise."""
    sc = load_plant_scenario(scenario) if isinstance(scenario, str) else scenario
    if sc.kind != "free_spindle":
        raise ValueError(f"teleoperation needs a free_spindle plant scenario, got kind {sc.kind!r}")
    if setting is not None:
        sc = copy.deepcopy(sc)
        sc.initial_pose = list(setting.start)
        sc.sensors.pose_std = list(setting.noise["pose_std"])
        sc.sensors.force_std = float(setting.noise["force_std"])
    sc.validate()
    return sc


def _setting(task: TaskSetting | str | Path | None) -> TaskSetting | None:
    if task is None or isinstance(task, TaskSetting):
        return task
    return load_task_setting(task)


def MakeTeleopDiagram(
    scenario: PlantScenario | str,
    device: InputDevice,
    meshcat: Any = None,
    *,
    limits: TeleopLimits | None = None,
    poll_period: float = DEFAULT_POLL_PERIOD,
    record_period: float = DEFAULT_RECORD_PERIOD,
    task: TaskSetting | str | Path | None = None,
) -> Diagram:
    """The free-part plant with the hand following a :class:`TeleopCommandSource`.

    Parameters
    ----------
    scenario
        A ``free_spindle`` plant scenario or its name in the bundled ``plant.yaml``.
    device
        The :class:`InputDevice` that moves the set-point.
    meshcat : pydrake.geometry.Meshcat, optional
        Draws the scene, the contact forces and the set-point (an orange bar).
    limits
        The set-point's :class:`TeleopLimits`; default: its defaults for the spindle,
        :func:`task_limits` (from the task's geometry and the hand's gains) for a ``task``.
    poll_period
        Input polling period, s.
    record_period
        Period of the loggers, s (a multiple of the sensor period).
    task
        A task directory (``hds-pbd task build``) or its
        :class:`~hds_pbd.demonstration.task_setting.TaskSetting`: its free part at its start
        pose, its sensor noise (the scenario's seed), its load cells, and the truth labelled
        with its catalogue. ``None``: the spindle.

    Returns
    -------
    Diagram
        Named ``"teleoperation"``, with subsystems ``plant``, ``spindle_pose_sensor``,
        ``support_force_sensor``, ``true_support_force``, ``ground_truth``
        (:class:`~hds_pbd.systems.GroundTruthFormation`), ``teleop``
        (:class:`TeleopCommandSource`) and loggers ``log_<signal>``. Output ports
        ``teleop.desired_state``, ``teleop.finished``, ``truth.formation`` (abstract str),
        ``sensors.spindle_pose`` (the part's pose) and ``sensors.<cell>_force`` per load
        cell (the spindle's ``sensors.left_force``, ``sensors.right_force``).

    Raises
    ------
    InputError
        When ``task`` is no built task directory.
    """
    from hds_pbd.contact.labelling import FormationLabeller
    from hds_pbd.demonstration.free_spindle import AddFreePart, AddFreeSpindle
    from hds_pbd.plant import AddSpindleVisualization
    from hds_pbd.plant.builders import initial_task_pose
    from hds_pbd.plant.dimensions import DIMENSIONS
    from hds_pbd.systems import GroundTruthFormation

    setting = _setting(task)
    sc = _scenario(scenario, setting)
    builder = DiagramBuilder()
    if setting is None:
        free = AddFreeSpindle(sc, builder)
        truth_system = GroundTruthFormation(free.plant, min_force=LOADED_FORCE)
        marker_size = (DIMENSIONS.layout.spindle_height, DIMENSIONS.spindle.free_length)
    else:
        free = AddFreePart(sc, builder, setting.plant)
        contact = setting.contact
        truth_system = GroundTruthFormation(
            free.plant,
            FormationLabeller(contact.catalogue, contact.geometry),
            min_force=LOADED_FORCE,
            load_cells=setting.load_cells,
        )
        xs = [v.xy[0] for v in contact.geometry.task.part.vertices]
        marker_size = (setting.plant.plane_height, max(xs) - min(xs))
        if limits is None:
            limits = task_limits(contact.geometry.task, sc.hand.kp)
    plant, scene_graph = free.plant, free.scene_graph
    pose_sensor, force_sensor = free.pose_sensor, free.force_sensor
    truth = builder.AddNamedSystem("ground_truth", truth_system)
    builder.Connect(pose_sensor.GetOutputPort("true_pose"), truth.GetInputPort("true_pose"))
    builder.Connect(plant.get_contact_results_output_port(), truth.GetInputPort("contact_results"))
    start = initial_task_pose(sc)
    teleop = builder.AddNamedSystem(
        "teleop", TeleopCommandSource(device, start, limits, period=poll_period)
    )
    builder.Connect(pose_sensor.GetOutputPort("spindle_pose"), teleop.GetInputPort("spindle_pose"))
    builder.Connect(
        teleop.GetOutputPort("desired_state"), plant.get_desired_state_input_port(free.hand)
    )
    builder.ExportOutput(teleop.GetOutputPort("desired_state"), "teleop.desired_state")
    builder.ExportOutput(teleop.GetOutputPort("finished"), "teleop.finished")
    builder.ExportOutput(truth.GetOutputPort("formation"), "truth.formation")
    builder.ExportOutput(pose_sensor.GetOutputPort("spindle_pose"), "sensors.spindle_pose")
    for cell in free.model.load_cells:
        builder.ExportOutput(force_sensor.GetOutputPort(f"{cell}_force"), f"sensors.{cell}_force")
    logged = {**free.logged_ports(), "cmd": teleop.GetOutputPort("desired_state")}
    for name, port in logged.items():
        LogVectorOutput(port, builder, record_period).set_name(f"log_{name}")
    if meshcat is not None:
        AddSpindleVisualization(builder, plant, scene_graph, meshcat)
        origin, yaw = free.model.origin, free.model.yaw
        marker = builder.AddNamedSystem(
            "setpoint_marker", SetpointMarker(meshcat, *marker_size, origin=origin, yaw=yaw)
        )
        builder.Connect(teleop.GetOutputPort("desired_state"), marker.GetInputPort("desired_state"))
    diagram = builder.Build()
    diagram.set_name("teleoperation")
    return diagram


@dc.dataclass(frozen=True)
class TeleopSession:
    """The outcome of :func:`run_teleop`.

    Attributes
    ----------
    recording
        The session's recording.
    stop_reason
        ``"finish"`` (key, button or script), ``"seated"`` (seated for ``seated_hold``),
        ``"time limit"`` or ``"interrupted"`` (Ctrl-C).
    simulated_s
        Simulated time, s.
    wall_s
        Wall-clock time of the simulation, s.
    """

    recording: Recording
    stop_reason: str
    simulated_s: float
    wall_s: float


def run_teleop(
    device: InputDevice,
    *,
    scenario: PlantScenario | str = "free_spindle",
    meshcat: Any = None,
    time_limit: float = 120.0,
    realtime: bool | None = None,
    seated_hold: float | None = 1.0,
    limits: TeleopLimits | None = None,
    poll_period: float = DEFAULT_POLL_PERIOD,
    record_period: float = DEFAULT_RECORD_PERIOD,
    progress: Callable[[str], None] | None = None,
    task: TaskSetting | str | Path | None = None,
) -> TeleopSession:
    """Run a teleoperation session and record it.

    Parameters
    ----------
    device
        The :class:`InputDevice`.
    scenario
        A ``free_spindle`` plant scenario or its name (its sensor noise and seed apply).
    meshcat : pydrake.geometry.Meshcat, optional
        Where the person watches (and clicks).
    time_limit
        Longest session, simulated s.
    realtime
        Pace the simulation to the wall clock; default: when the device is interactive.
    seated_hold
        End once the ground truth has been *seated* this long, s; ``None``: never.
    limits, poll_period, record_period
        See :func:`MakeTeleopDiagram`.
    progress
        Called with a status line every simulated second.
    task
        A task directory (``hds-pbd task build``) to demonstrate instead of the spindle
        (see :func:`MakeTeleopDiagram`): the session ends seated in its goal formation, and
        the recording has the format of ``hds-pbd demonstrate --task DIR`` (its load cells'
        ``f_<cell>_x, f_<cell>_y`` columns, ``load_cells`` and ``task_model`` in the
        header).

    Returns
    -------
    TeleopSession

    Raises
    ------
    ValueError
        On a non-positive time limit or record period, or a scenario that is not a free
        spindle.
    InputError
        When ``task`` is no built task directory.
    """
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be finite and > 0, got {time_limit!r}")
    setting = _setting(task)
    sc = _scenario(scenario, setting)
    ratio = record_period / sc.sensors.period
    if not (math.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < WHOLE_RATIO_TOL):
        raise ValueError(
            f"record_period must be a whole multiple of the sensor period, got {record_period!r}"
        )
    realtime = device.interactive if realtime is None else bool(realtime)
    diagram = MakeTeleopDiagram(
        sc,
        device,
        meshcat,
        limits=limits,
        poll_period=poll_period,
        record_period=record_period,
        task=setting,
    )
    if setting is not None and limits is None:
        limits = diagram.GetSubsystemByName("teleop").limits
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(1.0 if realtime else 0.0)
    simulator.Initialize()
    context = simulator.get_context()
    finished_port = diagram.GetOutputPort("teleop.finished")
    truth_port = diagram.GetOutputPort("truth.formation")

    def stop_on_finish(root: Context) -> EventStatus:  # after every step; 2 samples at least
        if root.get_time() >= record_period - TIME_SLACK_S and finished_port.Eval(root)[0] > 0.5:
            return EventStatus.ReachedTermination(diagram, "finish")
        return EventStatus.Succeeded()

    simulator.set_monitor(stop_on_finish)
    chunk = 0.05
    t, reported, seated_since = 0.0, 0.0, None
    reason = "time limit"
    wall0 = time.perf_counter()
    try:
        while t < time_limit - TIME_SLACK_S:
            t = min(time_limit, t + chunk)
            simulator.AdvanceTo(t)
            if finished_port.Eval(context)[0] > 0.5:
                reason = "finish"
                break
            if progress is not None and t - reported >= 1.0 - TIME_SLACK_S:
                reported = t
                progress(f"{t:.0f} s, formation {truth_port.Eval(context)}")
            if seated_hold is not None:
                if truth_port.Eval(context) == SEATED_ID:
                    seated_since = t if seated_since is None else seated_since
                    if t - seated_since >= seated_hold - TIME_SLACK_S:
                        reason = "seated"
                        break
                else:
                    seated_since = None
    except KeyboardInterrupt:
        reason = "interrupted"
    wall = time.perf_counter() - wall0
    session = {
        "stop_reason": reason,
        "time_limit_s": time_limit,
        "realtime": realtime,
        "poll_period_s": poll_period,
        "limits": {
            k: list(v) if isinstance(v, tuple) else v
            for k, v in dc.asdict(limits or TeleopLimits()).items()
        },
    }
    rec = _to_recording(diagram, context, sc, device, session, wall, setting)
    return TeleopSession(rec, reason, float(context.get_time()), wall)


def _to_recording(
    diagram: Diagram,
    context: Context,
    scenario: PlantScenario,
    device: InputDevice,
    session: dict[str, Any],
    wall: float,
    setting: TaskSetting | None = None,
) -> Recording:
    """The session's logs as a recording (the demonstrator's columns and rounding)."""
    from hds_pbd.demonstration.free_spindle import logged_names, session_samples
    from hds_pbd.demonstration.writer import number_column, session_recording
    from hds_pbd.plant.part_plant import spindle_plant_model

    model = spindle_plant_model() if setting is None else setting.plant
    logs = {}
    for name in (*logged_names(model.load_cells), "cmd"):
        sink = diagram.GetSubsystemByName(f"log_{name}")
        logs[name] = sink.FindLog(context)
    plant = diagram.GetSubsystemByName("plant")
    times = np.round(logs["pose"].sample_times(), 6)
    n = len(times)
    if n < 2:
        raise ValueError(f"the session is too short to record ({n} sample)")
    data = {name: log.data().T for name, log in logs.items()}
    samples = session_samples(plant, model, times, data)
    cmd = data["cmd"][:n]
    s = scenario.sensors
    lead = {
        "task": TASK_NAME if setting is None else setting.name,
        "source": "hds_pbd.teleop (teleoperated, free_spindle plant, hydroelastic)",
        "strategy": "teleoperation",
        "device": device.name,
        "seed": int(s.seed),
        "noise": {"pose_std": list(s.pose_std), "force_std": float(s.force_std)},
        "sensor_period_s": s.period,
        "record_period_s": round(float(times[1] - times[0]), 6),
        "time_step_s": scenario.plant_config.time_step,
    }
    names = ("cmd_x", "cmd_y", "cmd_theta", "cmd_vx", "cmd_vy", "cmd_vtheta")
    units = ("m", "m", "rad", "m/s", "m/s", "rad/s")
    tail = {}
    if isinstance(device, ScriptedInput) and device.source is not None:
        tail["script"] = device.source
    return session_recording(
        samples,
        lead=lead,
        middle=session,
        after_truth={},
        wall_s=wall,
        columns={name: number_column(cmd[:, k]) for k, name in enumerate(names)},
        units=dict(zip(names, units)),
        tail=tail,
        contact=None if setting is None else setting.contact,
        task_header=None if setting is None else setting.header,
    )


def session_text(session: TeleopSession, path: str | Path | None = None) -> str:
    """A few lines about a session: device, duration, stop reason, truth path, seated."""
    from hds_pbd.metrics import state_path

    rec = session.recording
    h = rec.header
    lines = [
        f"teleoperation with the {h.get('device')}  {session.simulated_s:.2f} s simulated in "
        f"{session.wall_s:.1f} s wall  {len(rec)} samples  stopped: {session.stop_reason}",
        f"truth path {'-'.join(state_path(rec.truth or []))}",
        f"seated {'yes' if h.get('seated') else 'no'}",
    ]
    if path is not None:
        lines.append(f"wrote {path}")
    return "\n".join(lines)
