"""A person's sketch of a strategy as a file: the waypoints a simulated hand moves through.

A sketch is a YAML file of segments, each a one-key mapping, run in order by the simulated
hand (:mod:`hds_pbd.demonstration.hand`) with the demonstrator's seeded human variation
(:class:`~hds_pbd.demonstration.plans.Style`: speed, wiggle, hesitations, back-off and
retry)::

    version: 1
    task: spindle                       # the task model's name
    strategy: head=guided,body=direct-body
    segments:
      - hold: {duration: 0.3}
      - move: {to: [x, y, theta], duration: 1.4, wiggle: true}
      - move: {by: [dx, dy, dtheta], duration: 0.3}
      - move: {to: [x, y, theta], duration: 1.2, pivot: [px, py]}
      - push: {velocity: [vx, vy, omega], fixture: left, force: 1.0, timeout: 3.0, retry: true}
      - push: {velocity: [vx, vy, omega], compression: 0.018, timeout: 2.0}

Units: m, rad, s, m/s, rad/s, N. Poses are the part frame's (x, y, θ) in the task frame.

``move``
    Blend the hand (cosine profile) to the pose ``to``, or by the offset ``by`` from where
    the segment starts, in ``duration``; ``wiggle`` lets the style's wiggle apply (free
    moves only); ``pivot`` blends the distance and bearing from that task-plane point
    instead of the coordinates (an arc, e.g. about a contact).
``push``
    Move at ``velocity`` until a contact is felt: the force on the load cell of
    ``fixture`` (any load cell when left out) over ``force``, or the compliant element's
    compression over ``compression``; at most ``timeout``. ``retry`` lets the style back
    off and try once more; ``pivot`` turns about that point at the velocity's θ̇.
``hold``
    Keep the current desired pose for ``duration``.

Durations, velocities and timeouts are the person's before the style's speed factor.
:func:`load_waypoints` reads a file, every error naming the file, line, key and value;
:func:`format_waypoints` writes one that reads back to the same segments, bit for bit.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hds_pbd.demonstration.plans import Guarded, Hold, Move, Segment, Strategy
from hds_pbd.errors import InputError
from hds_pbd.safeio import compose_yaml, load_yaml, read_text
from hds_pbd.yaml_reader import YamlReader, yaml_lines

__all__ = [
    "FORMAT_VERSION",
    "Sketch",
    "bundled_sketch_path",
    "check_fixtures",
    "format_waypoints",
    "load_waypoints",
    "parse_waypoints",
    "plan_demonstration",
    "shipped_sketch_paths",
    "sketch_name",
    "strategy_sketch",
]

FORMAT_VERSION = 1
"""The sketch format this module reads."""

ANY_FIXTURE = "any"
"""A push that stops on the force of any load cell (``fixture`` left out)."""


@dc.dataclass(frozen=True)
class Sketch:
    """A strategy's sketch: what a file of waypoints holds.

    Attributes
    ----------
    task
        The task model's name (``"spindle"``).
    strategy
        The strategy's name (for the spindle, ``"head=NAME,body=NAME"``).
    segments
        The hand's segments in order (:class:`Move`, :class:`Guarded`, :class:`Hold`).
    description
        Free text.
    source
        The file it was read from (``""`` when made in code).
    """

    task: str
    strategy: str
    segments: tuple[Segment, ...]
    description: str = ""
    source: str = ""


def _segment(r: YamlReader, data: Any, path: str) -> Segment:
    if not isinstance(data, dict) or len(data) != 1:
        raise r.error("a segment is one of {move: ...}, {push: ...}, {hold: ...}", path, data)
    ((kind, body),) = data.items()
    at = f"{path}.{kind}"
    if kind == "hold":
        d = r.mapping(body, at, ("duration",))
        return Hold(r.number(d["duration"], f"{at}.duration", minimum=0))
    if kind == "move":
        d = r.mapping(body, at, ("duration",), ("to", "by", "wiggle", "pivot"))
        if ("to" in d) == ("by" in d):
            raise r.error("give the pose to move to (to) or the offset (by), not both", at)
        key = "to" if "to" in d else "by"
        pivot = d.get("pivot")
        return Move(
            target=r.vector(d[key], f"{at}.{key}", 3),  # type: ignore[arg-type]
            duration=r.number(d["duration"], f"{at}.duration", above=0),
            relative=key == "by",
            wiggle=r.flag(d.get("wiggle", False), f"{at}.wiggle"),
            pivot=None if pivot is None else r.vector(pivot, f"{at}.pivot", 2),  # type: ignore[arg-type]
        )
    if kind == "push":
        d = r.mapping(
            body,
            at,
            ("velocity",),
            ("fixture", "force", "compression", "timeout", "retry", "pivot"),
        )
        force = r.number(d.get("force", 0.0), f"{at}.force", minimum=0)
        compression = r.number(d.get("compression", 0.0), f"{at}.compression", minimum=0)
        if force == 0.0 and compression == 0.0:
            raise r.error("a push stops on a force or a compression: give one > 0", at)
        pivot = d.get("pivot")
        return Guarded(
            velocity=r.vector(d["velocity"], f"{at}.velocity", 3),  # type: ignore[arg-type]
            side=r.name(d.get("fixture", ANY_FIXTURE), f"{at}.fixture"),
            force=force,
            delta=compression,
            timeout=r.number(d.get("timeout", 2.0), f"{at}.timeout", above=0),
            retry=r.flag(d.get("retry", False), f"{at}.retry"),
            pivot=None if pivot is None else r.vector(pivot, f"{at}.pivot", 2),  # type: ignore[arg-type]
        )
    raise r.error("unknown segment (move, push or hold)", path, kind)


def parse_waypoints(text: str, source: str = "<waypoints>") -> Sketch:
    """A sketch from YAML text (see the module docstring).

    Raises
    ------
    InputError
        Naming ``source``, the line, the key and the value at fault.
    """
    r = YamlReader(source, yaml_lines(compose_yaml(text, source)))
    d = r.mapping(
        load_yaml(text, source), "", ("version", "task", "strategy", "segments"), ("description",)
    )
    if d["version"] != FORMAT_VERSION:
        raise r.error(
            f"unknown format version (this reads {FORMAT_VERSION})", "version", d["version"]
        )
    items = d["segments"]
    if not isinstance(items, list) or not items:
        raise r.error("must be a non-empty list of segments", "segments", items)
    return Sketch(
        task=r.name(d["task"], "task"),
        strategy=r.text(d["strategy"], "strategy"),
        segments=tuple(_segment(r, s, f"segments[{i}]") for i, s in enumerate(items)),
        description=r.text(d.get("description", ""), "description"),
        source=source,
    )


def load_waypoints(path: str | Path) -> Sketch:
    """Read a sketch file.

    Raises
    ------
    InputError
        On a missing or unreadable file, or a value at fault (file, line, key, value).
    """
    shown = str(path)
    return parse_waypoints(read_text(shown, "waypoints file"), shown)


def _numbers(values: Sequence[float]) -> str:
    # repr: the shortest text that reads back to the same float.
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _line(seg: Segment) -> str:
    if isinstance(seg, Hold):
        return f"hold: {{duration: {float(seg.duration)!r}}}"
    if isinstance(seg, Move):
        key = "by" if seg.relative else "to"
        parts = [f"{key}: {_numbers(seg.target)}", f"duration: {float(seg.duration)!r}"]
        if seg.wiggle:
            parts.append("wiggle: true")
        if seg.pivot is not None:
            parts.append(f"pivot: {_numbers(seg.pivot)}")
        return "move: {" + ", ".join(parts) + "}"
    parts = [f"velocity: {_numbers(seg.velocity)}"]
    if seg.side != ANY_FIXTURE:
        parts.append(f"fixture: {seg.side}")
    if seg.force:
        parts.append(f"force: {float(seg.force)!r}")
    if seg.delta:
        parts.append(f"compression: {float(seg.delta)!r}")
    parts.append(f"timeout: {float(seg.timeout)!r}")
    if seg.retry:
        parts.append("retry: true")
    if seg.pivot is not None:
        parts.append(f"pivot: {_numbers(seg.pivot)}")
    return "push: {" + ", ".join(parts) + "}"


def format_waypoints(sketch: Sketch, comment: str = "") -> str:
    """The YAML text of a sketch; :func:`parse_waypoints` reads it back to equal segments.

    Parameters
    ----------
    sketch
        What to write.
    comment
        Lines put at the top as ``#`` comments.
    """
    head = "".join(f"# {line}".rstrip() + "\n" for line in comment.splitlines())
    lines = [
        f"version: {FORMAT_VERSION}",
        f"task: {sketch.task}",
        f"strategy: {sketch.strategy}",
    ]
    if sketch.description:
        lines.append(f"description: {sketch.description!r}")
    lines.append("segments:")
    lines += [f"  - {_line(s)}" for s in sketch.segments]
    return head + "\n".join(lines) + "\n"


def bundled_sketch_path(task: str, name: str) -> Path:
    """The shipped sketch ``models/<task>/demonstrations/<name>.yaml``.

    Found beside the imported package: inside it in an installed wheel (``hds_pbd/models``),
    next to it in a source checkout (``models/``).

    Raises
    ------
    InputError
        When no such file is shipped, naming the ones that are.
    """
    package = Path(__file__).resolve().parents[1]
    for directory in (package / "models", package.parent / "models"):
        folder = directory / task / "demonstrations"
        if (folder / f"{name}.yaml").is_file():
            return folder / f"{name}.yaml"
    known = [p.stem for p in shipped_sketch_paths(task)]
    raise InputError(
        f"no shipped sketch {name!r} of task {task!r} (shipped: {', '.join(known) or 'none'})",
        field="waypoints",
        value=name,
    )


def shipped_sketch_paths(task: str) -> list[Path]:
    """Every shipped sketch ``models/<task>/demonstrations/*.yaml`` of a task, by name
    (inside the package in an installed wheel, next to it in a source checkout; the first
    found of each name); empty for a task that ships none."""
    package = Path(__file__).resolve().parents[1]
    found: dict[str, Path] = {}
    for directory in (package / "models", package.parent / "models"):
        folder = directory / task / "demonstrations"
        if folder.is_dir():
            for path in sorted(folder.glob("*.yaml")):
                found.setdefault(path.stem, path)
    return [found[name] for name in sorted(found)]


def check_fixtures(sketch: Sketch, load_cells: Sequence[str]) -> None:
    """Check that every push of ``sketch`` stops on one of ``load_cells`` (or on any).

    Raises
    ------
    InputError
        Naming the sketch's file, the segment and the fixture that has no load cell.
    """
    for i, seg in enumerate(sketch.segments):
        if isinstance(seg, Guarded) and seg.side != ANY_FIXTURE and seg.side not in load_cells:
            raise InputError(
                f"no load cell on fixture {seg.side!r} of task {sketch.task!r} "
                f"(load cells: {', '.join(load_cells)})",
                source=sketch.source or None,
                field=f"segments[{i}].push.fixture",
                value=seg.side,
            )


def sketch_name(strategy: Strategy) -> str:
    """The file name (without ``.yaml``) of a spindle strategy's shipped sketch:
    ``"guided+push-forward"``."""
    return f"{strategy.head}+{strategy.body}"


def strategy_sketch(strategy: Strategy) -> Sketch:
    """The shipped sketch of one of the spindle's strategies (seed 001's Table 1),
    ``models/spindle/demonstrations/<head>+<body>.yaml``.

    Raises
    ------
    InputError
        When the file is missing, or names another task or strategy than asked for.
    """
    path = bundled_sketch_path("spindle", sketch_name(strategy))
    sketch = load_waypoints(path)
    if (sketch.task, sketch.strategy) != ("spindle", strategy.text()):
        raise InputError(
            f"the sketch is of task {sketch.task!r}, strategy {sketch.strategy!r}, "
            f"not spindle, {strategy.text()!r}",
            source=str(path),
        )
    return sketch


def plan_demonstration(strategy: Strategy) -> list[Segment]:
    """The nominal plan (no style) of a spindle strategy: its shipped sketch's segments,
    from the start pose to seated (see :func:`strategy_sketch`)."""
    return list(strategy_sketch(strategy).segments)
