"""Reading a task model file: :func:`load_task_model`, every error at its key and line."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any

from hds_pbd.errors import InputError
from hds_pbd.safeio import compose_yaml, load_yaml, read_text
from hds_pbd.task_model.model import (
    AssemblyTask,
    Compliance,
    Edge,
    Fixture,
    Goal,
    Grasp,
    Material,
    MonitorTuning,
    Part,
    Piece,
    Region,
    Sensors,
    Vertex,
    Workspace,
)
from hds_pbd.task_model.polygons import inside_or_on, not_simple, polygon_area, turns
from hds_pbd.yaml_reader import YamlReader, yaml_lines

__all__ = ["bundled_task_model_path", "load_task_model", "model_error", "parse_task_model"]

FORMAT_VERSION = 1
"""The task model format this module reads."""


def _material(r: YamlReader, data: Any, path: str) -> Material:
    d = r.mapping(
        data,
        path,
        ("friction", "hydroelastic"),
        (
            "hydroelastic_modulus",
            "resolution_hint",
            "relaxation_time",
            "hunt_crossley_dissipation",
            "hydroelastic_margin",
        ),
    )
    kind = r.choice(d["hydroelastic"], f"{path}.hydroelastic", ("compliant", "rigid"))
    modulus = hint = 0.0
    if kind == "compliant":
        for key in ("hydroelastic_modulus", "resolution_hint"):
            if key not in d:
                raise r.error("missing key (a compliant body needs it)", f"{path}.{key}")
        modulus = r.number(d["hydroelastic_modulus"], f"{path}.hydroelastic_modulus", above=0)
        hint = r.number(d["resolution_hint"], f"{path}.resolution_hint", above=0)
    else:
        for key in ("hydroelastic_modulus", "resolution_hint"):
            if key in d:
                raise r.error("only for a compliant body", f"{path}.{key}", d[key])
    return Material(
        friction=r.number(d["friction"], f"{path}.friction", minimum=0),
        hydroelastic=kind,
        hydroelastic_modulus=modulus,
        resolution_hint=hint,
        relaxation_time=r.number(
            d.get("relaxation_time", 0.01), f"{path}.relaxation_time", minimum=0
        ),
        hunt_crossley_dissipation=r.number(
            d.get("hunt_crossley_dissipation", 0.0), f"{path}.hunt_crossley_dissipation", minimum=0
        ),
        hydroelastic_margin=r.number(
            d.get("hydroelastic_margin", 0.0), f"{path}.hydroelastic_margin", minimum=0
        ),
    )


def _polygon(r: YamlReader, data: Any, path: str) -> list[tuple[float, float]]:
    """A checked counter-clockwise simple polygon of ``[x, y]`` points."""
    if not isinstance(data, list):
        raise r.error("must be a list of [x, y] points", path, data)
    pts = [r.vector(p, f"{path}[{i}]", 2) for i, p in enumerate(data)]
    _check_outline(r, pts, path)
    return pts


def _check_outline(r: YamlReader, pts: list, path: str) -> None:
    if len(pts) < 3:
        raise r.error(f"a polygon needs at least 3 vertices, got {len(pts)}", path)
    why = not_simple(pts)
    if why:
        raise r.error(f"polygon is not simple: {why}", path)
    area = polygon_area(pts)
    if area <= 0:
        raise r.error(
            f"polygon is not counter-clockwise (signed area {area:.6g} m²): list it the "
            "other way round",
            path,
        )


def _outline(
    r: YamlReader, owner: str, data: dict, path: str, clockwise: bool = False
) -> tuple[tuple[Vertex, ...], tuple[Edge, ...]]:
    """Vertices and edges of ``vertices:`` and ``edges:``, names generated where missing."""
    vpath = f"{path}.vertices"
    items = data["vertices"]
    if not isinstance(items, list):
        raise r.error("must be a list of vertices", vpath, items)
    vertices: list[Vertex] = []
    for i, item in enumerate(items):
        where = f"{vpath}[{i}]"
        if isinstance(item, dict):
            d = r.mapping(item, where, ("xy",), ("name", "description"))
            xy = r.vector(d["xy"], f"{where}.xy", 2)
            name = r.name(d["name"], f"{where}.name") if "name" in d else None
            text = r.text(d.get("description", ""), f"{where}.description")
        else:
            xy, name, text = r.vector(item, where, 2), None, ""
        vertices.append(
            Vertex(name or f"{owner}.v{i + 1}", (xy[0], xy[1]), text, generated=name is None)
        )
    _check_outline(r, [v.xy for v in vertices], vpath)
    n = len(vertices)
    epath = f"{path}.edges"
    entries = data.get("edges")
    if entries is None:
        entries = [None] * n
    if not isinstance(entries, list) or len(entries) != n:
        raise r.error(f"must be a list of {n} edges, one per side of the outline", epath)
    edges: list[Edge] = []
    for k, item in enumerate(entries):
        where = f"{epath}[{k}]"
        name, text = None, ""
        if isinstance(item, dict):
            d = r.mapping(item, where, (), ("name", "description"))
            name = r.name(d["name"], f"{where}.name") if "name" in d else None
            text = r.text(d.get("description", ""), f"{where}.description")
        elif item is not None:
            name = r.name(item, where)
        start, end = (k + 1) % n, k
        if not clockwise:
            start, end = end, start
        edges.append(Edge(name or f"{owner}.e{k + 1}", start, end, text, generated=name is None))
    return tuple(vertices), tuple(edges)


def _part(r: YamlReader, data: Any) -> Part:
    path = "part"
    d = r.mapping(
        data,
        path,
        ("name", "vertices", "shape", "mass", "material"),
        ("edges", "compliance"),
    )
    name = r.name(d["name"], f"{path}.name")
    vertices, edges = _outline(r, name, d, path)
    if any(t <= 0 for t in turns([v.xy for v in vertices])):
        raise r.error("the part's outline must be convex (no straight or inward vertex)", path)
    sd = r.mapping(d["shape"], f"{path}.shape", ("kind",), ("height",))
    shape = r.choice(sd["kind"], f"{path}.shape.kind", ("extrusion", "cylinder"))
    height = None
    if shape == "extrusion":
        if "height" not in sd:
            raise r.error("missing key (an extrusion needs it)", f"{path}.shape.height")
        height = r.number(sd["height"], f"{path}.shape.height", above=0)
    elif "height" in sd:
        raise r.error("only for an extrusion", f"{path}.shape.height", sd["height"])
    compliance = None
    if "compliance" in d:
        compliance = _compliance(r, d["compliance"], f"{path}.compliance", vertices)
    return Part(
        name=name,
        vertices=vertices,
        edges=edges,
        shape=shape,
        height=height,
        mass=r.number(d["mass"], f"{path}.mass", above=0),
        material=_material(r, d["material"], f"{path}.material"),
        compliance=compliance,
    )


def _compliance(r: YamlReader, data: Any, path: str, vertices: tuple[Vertex, ...]) -> Compliance:
    d = r.mapping(
        data,
        path,
        ("vertices", "direction", "stroke", "stiffness", "preload"),
        ("damping", "mass", "length", "overlap_margin"),
    )
    names = [v.name for v in vertices]
    moving = d["vertices"]
    if not isinstance(moving, list) or not moving:
        raise r.error("must be a non-empty list of part vertex names", f"{path}.vertices")
    idx: list[int] = []
    for i, m in enumerate(moving):
        where = f"{path}.vertices[{i}]"
        if m not in names:
            raise r.error(f"no such part vertex (the part has {', '.join(names)})", where, m)
        if names.index(m) in idx:
            raise r.error("duplicate name", where, m)
        idx.append(names.index(m))
    if len(idx) == len(names):
        raise r.error("the compliant element cannot carry every vertex", f"{path}.vertices")
    dx, dy = r.vector(d["direction"], f"{path}.direction", 2)
    norm = math.hypot(dx, dy)
    if norm == 0.0:
        raise r.error("must not be zero", f"{path}.direction", d["direction"])

    def optional(key: str) -> float | None:
        return r.number(d[key], f"{path}.{key}", above=0) if key in d else None

    return Compliance(
        vertices=tuple(sorted(idx)),
        direction=(dx / norm, dy / norm),
        stroke=r.number(d["stroke"], f"{path}.stroke", above=0),
        stiffness=r.number(d["stiffness"], f"{path}.stiffness", minimum=0),
        preload=r.number(d["preload"], f"{path}.preload", minimum=0),
        damping=r.number(d.get("damping", 0.0), f"{path}.damping", minimum=0),
        mass=optional("mass"),
        length=optional("length"),
        overlap_margin=optional("overlap_margin"),
    )


def _fixture(r: YamlReader, data: Any, path: str) -> Fixture:
    d = r.mapping(
        data,
        path,
        ("name", "vertices", "height", "mass", "material"),
        ("edges", "edge_direction", "pieces", "load_cell"),
    )
    name = r.name(d["name"], f"{path}.name")
    direction = r.choice(
        d.get("edge_direction", "counter-clockwise"),
        f"{path}.edge_direction",
        ("counter-clockwise", "clockwise"),
    )
    vertices, edges = _outline(r, name, d, path, clockwise=direction == "clockwise")
    outline = [v.xy for v in vertices]
    convex = all(t >= 0 for t in turns(outline))
    pieces: list[Piece] = []
    if "pieces" not in d:
        if not convex:
            raise r.error(
                "missing key (a non-convex fixture lists its convex pieces)", f"{path}.pieces"
            )
        pieces.append(Piece("body", tuple(outline)))
    else:
        ppath = f"{path}.pieces"
        if not isinstance(d["pieces"], dict) or not d["pieces"]:
            raise r.error("must be a mapping of piece name to [x, y] points", ppath)
        for key, value in d["pieces"].items():
            where = f"{ppath}.{key}"
            pname = r.name(key, where)
            pts = _polygon(r, value, where)
            if any(t < 0 for t in turns(pts)):
                raise r.error("a piece must be convex", where)
            for i, p in enumerate(pts):
                if not inside_or_on(p, outline):
                    raise r.error("corner outside the fixture's outline", f"{where}[{i}]", list(p))
            pieces.append(Piece(pname, tuple(pts)))
        total, area = sum(polygon_area(p.points) for p in pieces), polygon_area(outline)
        if abs(total - area) > 1e-9 * area:
            raise r.error(
                f"the pieces cover {total:.9g} m², the outline {area:.9g} m²: they must tile "
                "it without overlap",
                ppath,
            )
    return Fixture(
        name=name,
        vertices=vertices,
        edges=edges,
        pieces=tuple(pieces),
        height=r.number(d["height"], f"{path}.height", above=0),
        mass=r.number(d["mass"], f"{path}.mass", above=0),
        load_cell=r.flag(d.get("load_cell", True), f"{path}.load_cell"),
        material=_material(r, d["material"], f"{path}.material"),
    )


def _pose(r: YamlReader, data: Any, path: str, stroke: float) -> tuple[float, float, float, float]:
    x, y, theta, delta = r.vector(data, path, 4)
    if not 0.0 <= delta <= stroke:
        what = f"[0, {stroke:g}] (the stroke)" if stroke else "0 (the part is rigid)"
        raise r.error(f"δ (the 4th value) must be {what}", path, data)
    return (x, y, theta, delta)


def _bounds(r: YamlReader, data: Any, path: str, *, open_ended: bool) -> tuple[float, float]:
    """``[low, high]`` with low < high; ``null`` for an unbounded side where allowed."""
    if not isinstance(data, list) or len(data) != 2:
        what = "numbers or null" if open_ended else "numbers"
        raise r.error(f"must be a list [low, high] of two {what}", path, data)
    values = []
    for i, (v, unbounded) in enumerate(zip(data, (-math.inf, math.inf), strict=True)):
        if v is None and open_ended:
            values.append(unbounded)
        else:
            values.append(r.number(v, f"{path}[{i}]"))
    if not values[0] < values[1]:
        raise r.error("low must be less than high", path, data)
    return values[0], values[1]


def _region(r: YamlReader, data: Any) -> Region:
    d = r.mapping({} if data is None else data, "region", (), ("x", "y", "yaw"))
    unbounded = [None, None]
    yaw = _bounds(r, d.get("yaw", [-math.pi, math.pi]), "region.yaw", open_ended=False)
    if yaw[1] - yaw[0] > 2 * math.pi:
        raise r.error("the yaw range must be at most 2π wide", "region.yaw", d["yaw"])
    return Region(
        x=_bounds(r, d.get("x", unbounded), "region.x", open_ended=True),
        y=_bounds(r, d.get("y", unbounded), "region.y", open_ended=True),
        yaw=yaw,
    )


TOP_KEYS = ("version", "name", "part", "fixtures", "workspace", "grasp", "start", "goal")
OPTIONAL_TOP_KEYS = ("description", "sensors", "region", "monitor")


def parse_task_model(text: str, source: str = "<task model>") -> AssemblyTask:
    """Parse task model text; see :func:`load_task_model`."""
    data = load_yaml(text, source)
    r = YamlReader(source, yaml_lines(compose_yaml(text, source)))
    d = r.mapping(data, "", TOP_KEYS, OPTIONAL_TOP_KEYS)
    if d["version"] != FORMAT_VERSION:
        raise r.error(
            f"unsupported format version (this reads {FORMAT_VERSION})", "version", d["version"]
        )
    part = _part(r, d["part"])
    items = d["fixtures"]
    if not isinstance(items, list) or not items:
        raise r.error("must be a non-empty list of fixtures", "fixtures", items)
    fixtures = tuple(_fixture(r, f, f"fixtures[{i}]") for i, f in enumerate(items))
    _check_names(r, part, fixtures)

    w = r.mapping(
        d["workspace"], "workspace", ("plane_height", "robot_base"), ("origin", "yaw", "robot")
    )
    base = r.mapping(w["robot_base"], "workspace.robot_base", ("xy", "yaw"))
    workspace = Workspace(
        origin=r.vector(w.get("origin", [0.0, 0.0]), "workspace.origin", 2),
        yaw=r.number(w.get("yaw", 0.0), "workspace.yaw"),
        plane_height=r.number(w["plane_height"], "workspace.plane_height", above=0),
        robot=r.name(w.get("robot", "scorbot_er7"), "workspace.robot"),
        robot_base_xy=r.vector(base["xy"], "workspace.robot_base.xy", 2),
        robot_base_yaw=r.number(base["yaw"], "workspace.robot_base.yaw"),
    )
    g = r.mapping(d["grasp"], "grasp", ("finger_gap",), ("point", "yaw"))
    grasp = Grasp(
        point=r.vector(g.get("point", [0.0, 0.0]), "grasp.point", 2),
        yaw=r.number(g.get("yaw", 0.0), "grasp.yaw"),
        finger_gap=r.number(g["finger_gap"], "grasp.finger_gap", above=0),
    )
    stroke = part.stroke
    start = _pose(r, r.mapping(d["start"], "start", ("pose",))["pose"], "start.pose", stroke)
    gd = r.mapping(d["goal"], "goal", ("pose", "tolerance"))
    tol_keys = ("position", "angle") + (("compression",) if part.compliance else ())
    t = r.mapping(gd["tolerance"], "goal.tolerance", tol_keys)
    goal = Goal(
        pose=_pose(r, gd["pose"], "goal.pose", stroke),
        position_tolerance=r.number(t["position"], "goal.tolerance.position", above=0),
        angle_tolerance=r.number(t["angle"], "goal.tolerance.angle", above=0),
        compression_tolerance=(
            r.number(t["compression"], "goal.tolerance.compression", above=0)
            if part.compliance
            else None
        ),
    )
    region = _region(r, d.get("region"))
    if not region.contains(goal.pose):
        raise r.error(
            f"outside the region (x {_span(region.x)}, y {_span(region.y)}, yaw "
            f"{_span(region.yaw)})",
            "goal.pose",
            gd["pose"],
        )
    s = r.mapping(d.get("sensors", {}), "sensors", (), ("pose_std", "force_std", "period"))
    sensors = Sensors(
        pose_std=r.vector(s.get("pose_std", [0.0] * 4), "sensors.pose_std", 4, minimum=0),
        force_std=r.number(s.get("force_std", 0.0), "sensors.force_std", minimum=0),
        period=r.number(s.get("period", 0.001), "sensors.period", above=0),
    )
    m = r.mapping(d.get("monitor", {}), "monitor", (), ("squeeze",))
    monitor = MonitorTuning(squeeze=r.number(m.get("squeeze", 0.0), "monitor.squeeze", minimum=0))
    return AssemblyTask(
        name=r.name(d["name"], "name"),
        description=r.text(d.get("description", ""), "description").strip(),
        part=part,
        fixtures=fixtures,
        workspace=workspace,
        grasp=grasp,
        start=start,
        goal=goal,
        sensors=sensors,
        region=region,
        source=source,
        monitor=monitor,
    )


def _span(bounds: tuple[float, float]) -> str:
    return "[" + ", ".join("null" if math.isinf(b) else f"{b:g}" for b in bounds) + "]"


def _check_names(r: YamlReader, part: Part, fixtures: tuple[Fixture, ...]) -> None:
    """Object names, and vertex and edge names, unique in the task."""
    seen: dict[str, str] = {}
    owners = [("part", part)] + [(f"fixtures[{i}]", f) for i, f in enumerate(fixtures)]
    for path, obj in owners:
        if obj.name in seen:
            raise r.error(f"duplicate name (also {seen[obj.name]})", f"{path}.name", obj.name)
        seen[obj.name] = f"{path}.name"
    names: dict[str, str] = {}
    for path, obj in owners:
        for kind, items in (("vertices", obj.vertices), ("edges", obj.edges)):
            for i, item in enumerate(items):
                where = f"{path}.{kind}[{i}]"
                if item.name in names:
                    raise r.error(f"duplicate name (also {names[item.name]})", where, item.name)
                names[item.name] = where


def load_task_model(path: str | Path) -> AssemblyTask:
    """Read and check a task model file.

    Parameters
    ----------
    path
        The YAML file (format: ``docs/task_model.md``).

    Returns
    -------
    AssemblyTask
        The task, every name given or generated.

    Raises
    ------
    InputError
        On a missing, empty or broken file, an unknown or missing key, a value of the wrong
        kind or out of range, a polygon that is not simple, not counter-clockwise or has
        fewer than 3 vertices, a duplicate name: naming the file, the key, its line and the
        value.
    """
    source = str(path)
    return parse_task_model(read_text(source, "task model"), source)


def model_error(task: AssemblyTask, key: str, message: str, value: Any = None) -> InputError:
    """An :class:`InputError` at ``key`` of the file ``task`` was read from.

    For what is found wrong with a loaded model later (a goal pose that is no contact
    formation): the error names the file, the key's line (read from the file again, where
    it can be) and the value, as the loader's own errors do.

    Parameters
    ----------
    task
        The loaded model.
    key
        Dotted path of the key (``"goal.pose"``, ``"fixtures[0].vertices"``).
    message
        What is wrong.
    value
        The offending value, where there is one.
    """
    lines: dict[str, int] = {}
    # A model parsed from text, or a file gone since, has no lines: the error names none.
    with contextlib.suppress(InputError, OSError):
        lines = yaml_lines(compose_yaml(read_text(task.source, "task model"), task.source))
    return YamlReader(task.source, lines).error(message, key, value)


def bundled_task_model_path(name: str = "spindle") -> Path:
    """The shipped task model ``models/<name>/task_model.yaml``.

    Found beside the imported package: inside it in an installed wheel (``hds_pbd/models``),
    next to it in a source checkout (``models/``).
    """
    package = Path(__file__).resolve().parents[1]
    for directory in (package / "models", package.parent / "models"):
        candidate = directory / name / "task_model.yaml"
        if candidate.is_file():
            return candidate
    from importlib.resources import files

    return Path(str(files("hds_pbd.models"))) / name / "task_model.yaml"
