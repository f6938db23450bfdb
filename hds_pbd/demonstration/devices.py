"""Teleoperation's commands and input devices: a script, the Meshcat keyboard, a gamepad.

:class:`TeleopCommand` is a velocity (held until the next command) and one-shot steps;
:class:`TeleopLimits` bounds the set-point; an :class:`InputDevice` yields commands.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import yaml

from hds_pbd.errors import InputError
from hds_pbd.safeio import compose_yaml, read_text

if TYPE_CHECKING:
    from hds_pbd.task_model import AssemblyTask


@dc.dataclass(frozen=True)
class TeleopCommand:
    """What an input device asks of the set-point at one poll.

    Attributes
    ----------
    velocity
        (ẋ m/s, ẏ m/s, θ̇ rad/s), held until the next poll.
    step
        One-shot increments (x m, y m, θ rad), queued and paid out within the speed limits.
    finish
        End the session.
    """

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step: tuple[float, float, float] = (0.0, 0.0, 0.0)
    finish: bool = False


@dc.dataclass(frozen=True)
class TeleopLimits:
    """Limits on the hand's set-point.

    Attributes
    ----------
    max_speed
        Largest set-point speed in the plane, m/s.
    max_rate
        Largest set-point yaw rate, rad/s.
    lead
        Largest distance of the set-point ahead of the measured pose: in the plane, m, and
        in θ, rad (with the ``free_spindle`` gains, 8 mm and 0.06 rad press with at most
        16 N and 3 N·m).
    max_queue
        Largest queue of steps not yet paid out: in the plane, m, and in θ, rad.
    workspace
        The set-point's box: (x_min, x_max, y_min, y_max, θ_min, θ_max), m and rad.
    """

    max_speed: float = 0.05
    max_rate: float = 0.5
    lead: tuple[float, float] = (0.008, 0.06)
    max_queue: tuple[float, float] = (0.02, 0.2)
    workspace: tuple[float, float, float, float, float, float] = (
        -0.25,
        0.25,
        -0.20,
        0.06,
        -1.2,
        1.2,
    )

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        for name in ("max_speed", "max_rate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"TeleopLimits.{name} must be finite and > 0, got {v!r}")
        for name in ("lead", "max_queue"):
            v = getattr(self, name)
            if len(v) != 2 or not all(math.isfinite(a) and a > 0 for a in v):
                raise ValueError(f"TeleopLimits.{name} needs 2 finite values > 0, got {v!r}")
        w = self.workspace
        if (
            len(w) != 6
            or not all(math.isfinite(a) for a in w)
            or not all(w[2 * k] < w[2 * k + 1] for k in range(3))
        ):
            raise ValueError(f"TeleopLimits.workspace needs 3 finite (min < max) pairs, got {w!r}")


LEAD_WIDTH_FRACTION = 0.25
"""A task's set-point leads its part in the plane by at most this fraction of the part's
width (the spindle's default lead, 8 mm, is about a quarter of its 30 mm width)."""


def part_extent(task: AssemblyTask) -> tuple[float, float]:
    """The part's width and radius, m.

    The width is the least, over the part's edges, of the farthest vertex's distance from
    the edge's line (for the convex outline, its least width); the radius is the farthest
    vertex's distance from the part frame's origin.
    """
    xy = np.array([v.xy for v in task.part.vertices], dtype=float)
    widths = []
    for e in task.part.edges:
        a, b = xy[e.start], xy[e.end]
        d = b - a
        normal = np.array([-d[1], d[0]]) / float(np.linalg.norm(d))
        widths.append(float(np.max(np.abs((xy - a) @ normal))))
    return min(widths), float(np.max(np.linalg.norm(xy, axis=1)))


def task_limits(task: AssemblyTask, kp: Sequence[float]) -> TeleopLimits:
    """The set-point's limits for a task, from its geometry and the hand's gains.

    Speeds and the step queue are :class:`TeleopLimits`' defaults. The leash: in the
    plane, :data:`LEAD_WIDTH_FRACTION` of the part's width (:func:`part_extent`), pressing
    with at most ``kp[0]`` × that; in θ, the lead whose torque at ``kp[2]`` equals that
    force at the part's radius. The workspace box: the task region's bounds (where the
    formations are enumerated, so that the truth is defined), each open side closed at the
    fixtures' extent grown by the part's diameter, widened to hold the start and goal poses
    with the leash's room beyond them.

    Parameters
    ----------
    task
        The task model (``load_task_contact(DIR).geometry.task``).
    kp
        The hand's gains: x, y (N/m), θ (N·m/rad).

    Returns
    -------
    TeleopLimits
    """
    width, radius = part_extent(task)
    lead_xy = LEAD_WIDTH_FRACTION * width
    lead_theta = float(kp[0]) * lead_xy * radius / float(kp[2])
    fixtures = np.array([v.xy for f in task.fixtures for v in f.vertices], dtype=float)
    poses = np.array([task.start[:3], task.goal.pose[:3]], dtype=float)
    box = []
    for k, (low, high) in enumerate((task.region.x, task.region.y)):
        low = low if math.isfinite(low) else float(fixtures[:, k].min()) - 2 * radius
        high = high if math.isfinite(high) else float(fixtures[:, k].max()) + 2 * radius
        box += [
            min(low, float(poses[:, k].min()) - lead_xy),
            max(high, float(poses[:, k].max()) + lead_xy),
        ]
    box += [
        min(task.region.yaw[0], float(poses[:, 2].min()) - lead_theta),
        max(task.region.yaw[1], float(poses[:, 2].max()) + lead_theta),
    ]
    limits = TeleopLimits(lead=(lead_xy, lead_theta), workspace=tuple(box))  # type: ignore[arg-type]
    limits.validate()
    return limits


def _limit_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v if n <= limit else v * (limit / n)


class InputDevice(Protocol):
    """An input device, polled by :class:`TeleopCommandSource`.

    A device keeps no state of its own between polls: ``read`` returns an immutable reading
    (click counts, stick positions, the number of script steps started), the system keeps
    the previous reading in its abstract state, and ``command`` turns the pair into a
    command.
    """

    name: str
    """``"keyboard"``, ``"gamepad"``, ``"script"``: for the recording's header."""
    interactive: bool
    """Whether a person drives it (then a session runs in real time)."""

    def baseline(self) -> Any:
        """The reading before the session starts (click counts at that moment...)."""

    def read(self, t: float) -> Any:
        """The reading at simulated time ``t`` (s)."""

    def command(self, reading: Any, previous: Any) -> TeleopCommand:
        """The command from this poll's reading and the previous poll's."""


@dc.dataclass(frozen=True)
class ScriptStep:
    """A scripted command starting at ``t`` (s); ``line`` is its line in a script file."""

    t: float
    command: TeleopCommand
    line: int | None = None


class ScriptedInput:
    """Scripted commands: each step's velocity holds until the next step; its step
    increments and finish apply once, when it starts.

    Parameters
    ----------
    steps
        :class:`ScriptStep` or ``(t, TeleopCommand)`` pairs, times finite, >= 0, strictly
        increasing.
    source
        Where the steps came from (a file), for the header and messages.

    Raises
    ------
    InputError
        On a bad time, naming the source and line when known.
    """

    name = "script"
    interactive = False

    def __init__(
        self,
        steps: Sequence[ScriptStep | tuple[float, TeleopCommand]],
        source: str | None = None,
    ) -> None:
        out: list[ScriptStep] = []
        for k, s in enumerate(steps):
            step = s if isinstance(s, ScriptStep) else ScriptStep(float(s[0]), s[1])
            if not isinstance(step.command, TeleopCommand):
                raise InputError(
                    "must be a TeleopCommand", source=source, line=step.line, field=f"steps[{k}]"
                )
            if not (math.isfinite(step.t) and step.t >= 0):
                raise InputError(
                    "must be finite and >= 0",
                    source=source,
                    line=step.line,
                    field=f"steps[{k}].t",
                    value=step.t,
                )
            if out and not step.t > out[-1].t:
                raise InputError(
                    f"times must increase (the step before starts at {out[-1].t!r} s)",
                    source=source,
                    line=step.line,
                    field=f"steps[{k}].t",
                    value=step.t,
                )
            out.append(step)
        self.steps: tuple[ScriptStep, ...] = tuple(out)
        self.source = source
        self._times = np.array([s.t for s in out])

    @property
    def duration(self) -> float:
        """The start of the last step, s (0 without steps)."""
        return float(self._times[-1]) if len(self._times) else 0.0

    def baseline(self) -> int:
        return 0

    def read(self, t: float) -> int:
        """The number of steps started by ``t``."""
        return int(np.searchsorted(self._times, t + 1e-9, side="right"))

    def command(self, reading: int, previous: int) -> TeleopCommand:
        if reading <= 0:
            return TeleopCommand()
        started = self.steps[max(previous, 0) : reading]
        step = np.sum([s.command.step for s in started], axis=0) if started else np.zeros(3)
        return TeleopCommand(
            velocity=self.steps[reading - 1].command.velocity,
            step=tuple(float(v) for v in step),
            finish=any(s.command.finish for s in started),
        )


KEY_MAP: tuple[tuple[str, str, tuple[float, float, float] | None], ...] = (
    ("ArrowRight", "x+", (1.0, 0.0, 0.0)),
    ("KeyD", "x+", (1.0, 0.0, 0.0)),
    ("ArrowLeft", "x-", (-1.0, 0.0, 0.0)),
    ("KeyA", "x-", (-1.0, 0.0, 0.0)),
    ("ArrowUp", "y+", (0.0, 1.0, 0.0)),
    ("KeyW", "y+", (0.0, 1.0, 0.0)),
    ("ArrowDown", "y-", (0.0, -1.0, 0.0)),
    ("KeyS", "y-", (0.0, -1.0, 0.0)),
    ("KeyQ", "theta+", (0.0, 0.0, 1.0)),
    ("KeyE", "theta-", (0.0, 0.0, -1.0)),
    ("Enter", "finish", None),
)
"""The keyboard's keys: (JavaScript key code, label, step direction (x, y, θ) in units of
the step size; ``None`` for finish)."""


STEP_SLIDER = "teleop step, mm"
"""The keyboard's step-size slider (``=`` / ``-`` change it by 0.1 mm)."""


class MeshcatKeyboard:
    """Meshcat buttons bound to keys (:data:`KEY_MAP`); each click is one step.

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat
        Receives the buttons (named ``"x+ [ArrowRight]"`` ...) and the step slider.
    step_mm
        Initial step, mm (the slider spans 0.1-5 mm).
    angle_per_mm
        θ step per mm of step, rad (0.01: a 1 mm step turns 0.01 rad).
    """

    name = "keyboard"
    interactive = True

    def __init__(self, meshcat: Any, step_mm: float = 1.0, angle_per_mm: float = 0.01) -> None:
        self.meshcat = meshcat
        self.angle_per_mm = float(angle_per_mm)
        self.buttons = tuple(f"{label} [{code}]" for code, label, _ in KEY_MAP)
        self._directions = [d for _, _, d in KEY_MAP]
        for (code, _, _), name in zip(KEY_MAP, self.buttons):
            meshcat.AddButton(name, code)
        meshcat.AddSlider(STEP_SLIDER, 0.1, 5.0, 0.1, float(step_mm), "Minus", "Equal")

    def close(self) -> None:
        """Remove the buttons and the slider from Meshcat."""
        for name in self.buttons:
            self.meshcat.DeleteButton(name, False)
        self.meshcat.DeleteSlider(STEP_SLIDER, False)

    def baseline(self) -> tuple:
        return self.read(0.0)

    def read(self, t: float) -> tuple:
        """(click count of each button..., step in mm)."""
        counts = tuple(int(self.meshcat.GetButtonClicks(name)) for name in self.buttons)
        return (*counts, float(self.meshcat.GetSliderValue(STEP_SLIDER)))

    def command(self, reading: tuple, previous: tuple) -> TeleopCommand:
        step_mm = reading[-1]
        scale = np.array([1e-3 * step_mm, 1e-3 * step_mm, self.angle_per_mm * step_mm])
        step = np.zeros(3)
        finish = False
        for now, before, direction in zip(reading[:-1], previous[:-1], self._directions):
            clicks = max(int(now) - int(before), 0)  # a re-added button restarts at 0
            if direction is None:
                finish |= clicks > 0
            else:
                step += clicks * np.asarray(direction) * scale
        return TeleopCommand(step=tuple(float(v) for v in step), finish=finish)


GAMEPAD_MAP = {
    "left_x": 0,
    "left_y": 1,
    "right_x": 2,
    "dpad_up": 12,
    "dpad_down": 13,
    "dpad_left": 14,
    "dpad_right": 15,
    "bumper_left": 4,
    "bumper_right": 5,
    "start": 9,
}
"""Axes and buttons of the standard gamepad mapping that :class:`MeshcatGamepad` reads."""


class MeshcatGamepad:
    """``Meshcat.GetGamepad()``: sticks for velocity, D-pad and bumpers for steps, Start to
    finish (see the module docstring).

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat
    full_speed
        Set-point speed at full deflection: (m/s, rad/s).
    dead_band
        Stick deflections below this read zero; above it they are rescaled to reach full
        speed at full deflection.
    step
        D-pad step, m; bumper step, rad.
    """

    name = "gamepad"
    interactive = True

    def __init__(
        self,
        meshcat: Any,
        full_speed: tuple[float, float] = (0.04, 0.4),
        dead_band: float = 0.1,
        step: tuple[float, float] = (0.001, 0.01),
    ) -> None:
        if not 0 <= dead_band < 1:
            raise ValueError(f"dead_band must be in [0, 1), got {dead_band!r}")
        self.meshcat = meshcat
        self.full_speed = tuple(float(v) for v in full_speed)
        self.dead_band = float(dead_band)
        self.step = tuple(float(v) for v in step)

    def baseline(self) -> tuple:
        return (-1, (), ())

    def read(self, t: float) -> tuple:
        """(index or -1 without a gamepad, axes, button values)."""
        g = self.meshcat.GetGamepad()
        if g.index is None:
            return (-1, (), ())
        return (
            int(g.index),
            tuple(float(a) for a in g.axes),
            tuple(float(b) for b in g.button_values),
        )

    def _axis(self, axes: tuple, k: int) -> float:
        a = axes[k] if k < len(axes) else 0.0
        a = max(-1.0, min(1.0, a))
        m = abs(a) - self.dead_band
        return 0.0 if m <= 0 else math.copysign(m / (1.0 - self.dead_band), a)

    def command(self, reading: tuple, previous: tuple) -> TeleopCommand:
        index, axes, buttons = reading
        if index < 0:
            return TeleopCommand()
        before = previous[2] if previous[0] == index else ()

        def pressed(name: str) -> bool:  # a press: down now, up at the previous poll
            k = GAMEPAD_MAP[name]
            now = k < len(buttons) and buttons[k] > 0.5
            was = k < len(before) and before[k] > 0.5
            return now and not was

        v, w = self.full_speed
        g = GAMEPAD_MAP
        velocity = (
            v * self._axis(axes, g["left_x"]),
            -v * self._axis(axes, g["left_y"]),  # the browser's stick y is down-positive
            -w * self._axis(axes, g["right_x"]),
        )
        s, a = self.step
        step = (
            s * (pressed("dpad_right") - pressed("dpad_left")),
            s * (pressed("dpad_up") - pressed("dpad_down")),
            a * (pressed("bumper_left") - pressed("bumper_right")),
        )
        return TeleopCommand(
            velocity=tuple(float(x) for x in velocity),
            step=tuple(float(x) for x in step),
            finish=pressed("start"),
        )


_SCRIPT_KEYS = ("t", "vx", "vy", "vtheta", "dx", "dy", "dtheta", "finish")


def load_teleop_script(path: str | Path) -> ScriptedInput:
    """Load a teleoperation script (YAML).

    The file is a mapping with ``steps``, a list of mappings; each step has ``t`` (s, its
    start, strictly increasing) and any of ``vx``, ``vy`` (m/s), ``vtheta`` (rad/s) (the
    velocity until the next step; left out: 0), ``dx``, ``dy`` (m), ``dtheta`` (rad) (a
    one-shot step) and ``finish`` (true: end the session)::

        steps:
          - {t: 0.0, vx: 0.02}          # right at 20 mm/s ...
          - {t: 1.0}                    # ... for 1 s, then stop
          - {t: 1.5, dy: 0.005}         # a 5 mm step in +y
          - {t: 2.5, finish: true}

    Raises
    ------
    InputError
        On a missing, empty or broken file, a missing or unknown key, or a bad value,
        naming the file, the line, the key and the value.
    """
    source = str(path)
    return parse_teleop_script(read_text(source, "teleoperation script"), source)


def parse_teleop_script(text: str, source: str = "<script>") -> ScriptedInput:
    """Parse teleoperation script text; see :func:`load_teleop_script`."""
    node = compose_yaml(text, source)

    def line_of(n: yaml.Node) -> int:
        return n.start_mark.line + 1

    if not isinstance(node, yaml.MappingNode):
        raise InputError(
            "a teleoperation script must be a mapping with 'steps'",
            source=source,
            line=line_of(node) if node is not None else 1,
        )
    top = {k.value: (k, v) for k, v in node.value}
    for key, (k, _) in top.items():
        if key != "steps":
            raise InputError(
                "unknown key (expected steps)", source=source, line=line_of(k), field=key
            )
    if "steps" not in top:
        raise InputError("missing key", source=source, line=line_of(node), field="steps")
    steps_node = top["steps"][1]
    if not isinstance(steps_node, yaml.SequenceNode) or not steps_node.value:
        raise InputError(
            "must be a non-empty list of steps",
            source=source,
            line=line_of(steps_node),
            field="steps",
        )
    steps = []
    for i, item in enumerate(steps_node.value):
        where = f"steps[{i}]"
        if not isinstance(item, yaml.MappingNode):
            raise InputError(
                "a step must be a mapping such as {t: 0.0, vx: 0.01}",
                source=source,
                line=line_of(item),
                field=where,
            )
        values: dict[str, Any] = {}
        for k, v in item.value:
            key = k.value
            field = f"{where}.{key}"
            if key not in _SCRIPT_KEYS:
                raise InputError(
                    f"unknown key (expected {', '.join(_SCRIPT_KEYS)})",
                    source=source,
                    line=line_of(k),
                    field=field,
                )
            if key in values:
                raise InputError("given twice", source=source, line=line_of(k), field=field)
            value = yaml.safe_load(yaml.serialize(v))
            if key == "finish":
                if not isinstance(value, bool):
                    raise InputError(
                        "must be true or false",
                        source=source,
                        line=line_of(v),
                        field=field,
                        value=value,
                    )
            elif (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise InputError(
                    "must be a finite number",
                    source=source,
                    line=line_of(v),
                    field=field,
                    value=value,
                )
            values[key] = value
        if "t" not in values:
            raise InputError("missing key", source=source, line=line_of(item), field=f"{where}.t")
        command = TeleopCommand(
            velocity=tuple(float(values.get(k, 0.0)) for k in ("vx", "vy", "vtheta")),
            step=tuple(float(values.get(k, 0.0)) for k in ("dx", "dy", "dtheta")),
            finish=bool(values.get("finish", False)),
        )
        steps.append(ScriptStep(float(values["t"]), command, line=line_of(item)))
    return ScriptedInput(steps, source=source)
