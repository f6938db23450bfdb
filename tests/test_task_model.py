"""The task model loader: the shipped spindle file, hand-made small files, and their errors."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hds_pbd.errors import InputError
from hds_pbd.task_model import (
    NAME_PATTERN,
    bundled_task_model_path,
    load_task_model,
    parse_task_model,
    polygon_area,
)

# A 20 mm square peg above a 100 x 20 mm block: every key, few numbers.
MINIMAL = """\
version: 1
name: square
part:
  name: peg
  vertices: [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]
  shape: {kind: extrusion, height: 0.02}
  mass: 0.1
  material: {friction: 0.3, hydroelastic: rigid}
fixtures:
  - name: block
    height: 0.05
    mass: 1.0
    material: {friction: 0.5, hydroelastic: rigid}
    vertices: [[-0.05, 0.02], [0.05, 0.02], [0.05, 0.04], [-0.05, 0.04]]
workspace:
  plane_height: 0.1
  robot_base: {xy: [0.0, -0.5], yaw: 1.5707963267948966}
grasp: {finger_gap: 0.02}
start: {pose: [0.0, -0.05, 0.0, 0.0]}
goal:
  pose: [0.0, 0.0, 0.0, 0.0]
  tolerance: {position: 0.001, angle: 0.01}
"""


def parse(text: str):
    return parse_task_model(text, "model.yaml")


def error(text: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse(text)
    assert info.value.source == "model.yaml"
    return info.value


def test_minimal_model_and_its_defaults():
    task = parse(MINIMAL)
    assert task.name == "square" and task.description == "" and task.source == "model.yaml"
    part = task.part
    assert [v.name for v in part.vertices] == ["peg.v1", "peg.v2", "peg.v3", "peg.v4"]
    assert all(v.generated for v in part.vertices)
    # Edge k from vertex k to k + 1, named after its first vertex's position.
    assert [(e.name, e.start, e.end) for e in part.edges] == [
        ("peg.e1", 0, 1),
        ("peg.e2", 1, 2),
        ("peg.e3", 2, 3),
        ("peg.e4", 3, 0),
    ]
    assert part.compliance is None and part.stroke == 0.0
    assert part.half_length == pytest.approx(0.01) and part.half_width == pytest.approx(0.01)
    assert part.shape == "extrusion" and part.height == 0.02
    (block,) = task.fixtures
    assert block.load_cell is True  # default
    assert block.convex_vertices == (0, 1, 2, 3)
    assert [p.name for p in block.pieces] == ["body"]  # a convex fixture is its own piece
    assert block.material.relaxation_time == 0.01 and block.material.hydroelastic_modulus == 0
    assert task.friction == 0.3
    assert task.workspace.origin == (0.0, 0.0) and task.workspace.robot == "scorbot_er7"
    assert task.grasp.point == (0.0, 0.0) and task.grasp.yaw == 0.0
    assert task.goal.compression_tolerance is None
    assert task.sensors.pose_std == (0.0,) * 4 and task.sensors.period == 0.001
    inf = math.inf
    assert (task.region.x, task.region.y) == ((-inf, inf), (-inf, inf))
    assert task.region.yaw == (-math.pi, math.pi)
    assert task.monitor.squeeze == 0.0


def test_the_monitor_section_tunes_the_geometric_monitor():
    task = parse(MINIMAL + "monitor:\n  squeeze: 0.25\n")
    assert task.monitor.squeeze == 0.25
    e = error(MINIMAL + "monitor:\n  squeeze: -1\n")
    assert e.field == "monitor.squeeze" and "must be >= 0" in e.message
    e = error(MINIMAL + "monitor:\n  occam: 1\n")
    assert "occam" in str(e)
    assert load_task_model(bundled_task_model_path("spindle")).monitor.squeeze == 0.0
    assert load_task_model(bundled_task_model_path("peg_in_hole")).monitor.squeeze > 0


def test_spindle_file_names_and_numbers():
    task = load_task_model(bundled_task_model_path("spindle"))
    part = task.part
    assert [v.name for v in part.vertices] == ["a", "b", "c", "d"]
    assert [e.name for e in part.edges] == ["ab", "bc", "cd", "da"]
    assert part.half_length == pytest.approx(0.1375) and part.half_width == pytest.approx(0.015)
    c = part.compliance
    assert c.vertices == (0, 3) and c.direction == (1.0, 0.0) and c.stroke == 0.045
    assert (c.stiffness, c.preload, c.damping) == (150.0, 0.005, 2.0)
    left, right = task.fixtures
    assert (left.name, right.name) == ("left", "right")
    assert [left.vertices[i].name for i in left.convex_vertices] == list("FABCDE")
    assert [right.vertices[i].name for i in right.convex_vertices] == list("GLKJIH")
    assert [v.name for v in left.vertices if v.generated] == ["left.v4", "left.v5"]
    assert [v.name for v in right.vertices if v.generated] == ["right.v6", "right.v7"]
    # Right support: clockwise edges, so edge 9 runs from L (outer) to G (inner).
    e9 = right.edges[0]
    assert e9.name == "9" and right.vertices[e9.start].name == "L"
    assert right.vertices[e9.end].name == "G" and e9.description == "front edge"
    assert [p.name for p in left.pieces] == ["wall", "lip", "back"]
    assert sum(polygon_area(p.points) for p in left.pieces) == pytest.approx(
        polygon_area(left.points)
    )
    assert task.goal.pose == (-0.0025, 0.027, 0.0, 0.005) and task.start == (0, -0.08, 0, 0)
    assert task.workspace.robot_base_yaw == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    ("old", "new", "field", "line", "message"),
    [
        ("version: 1", "version: 2", "version", 1, "unsupported format version"),
        ("name: square", "name: square\ncolour: red", "colour", 3, "unknown key"),
        ("  mass: 0.1\n", "  mass: 0.1\n  colour: red\n", "part.colour", 8, "unknown key"),
        ("grasp: {finger_gap: 0.02}", "grasp: {}", "grasp.finger_gap", 18, "missing key"),
        (
            "[[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]",
            "[[-0.01, -0.01], [0.01, -0.01]]",
            "part.vertices",
            5,
            "at least 3 vertices, got 2",
        ),
        (  # clockwise
            "[[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]",
            "[[-0.01, 0.01], [0.01, 0.01], [0.01, -0.01], [-0.01, -0.01]]",
            "part.vertices",
            5,
            "not counter-clockwise",
        ),
        (  # a bow tie: sides 1 and 3 cross
            "[[-0.05, 0.02], [0.05, 0.02], [0.05, 0.04], [-0.05, 0.04]]",
            "[[-0.05, 0.02], [0.05, 0.04], [0.05, 0.02], [-0.05, 0.04]]",
            "fixtures[0].vertices",
            14,
            "not simple: sides 1 and 3 cross or touch",
        ),
        (
            "[[-0.05, 0.02], [0.05, 0.02], [0.05, 0.04], [-0.05, 0.04]]",
            "[[-0.05, 0.02], [0.05, 0.02], [0.05, 0.02], [-0.05, 0.04]]",
            "fixtures[0].vertices",
            14,
            "vertices 2 and 3 coincide",
        ),
        ("position: 0.001", "position: 0.0", "goal.tolerance.position", 22, "must be > 0"),
        ("angle: 0.01", "angle: -0.01", "goal.tolerance.angle", 22, "must be > 0"),
        ("friction: 0.3", "friction: -0.3", "part.material.friction", 8, "must be >= 0"),
        (
            "friction: 0.3",
            "friction: 0.3, hydroelastic_margin: -0.001",
            "part.material.hydroelastic_margin",
            8,
            "must be >= 0",
        ),
        ("mass: 1.0", "mass: heavy", "fixtures[0].mass", 12, "must be a number"),
        ("height: 0.05", "height: .nan", "fixtures[0].height", 11, "must be finite"),
        ("name: block", "name: my-block", "fixtures[0].name", 10, "letters, digits and _"),
        ("name: block", "name: peg", "fixtures[0].name", 10, "duplicate name (also part.name)"),
        ("hydroelastic: rigid}\nfixtures", "hydroelastic: soft}\nfixtures", None, 8, "one of"),
        ("[0.0, -0.05, 0.0, 0.0]", "[0.0, -0.05, 0.0, 0.001]", "start.pose", 19, "rigid"),
        ("[0.0, -0.05, 0.0, 0.0]", "[0.0, -0.05, 0.0]", "start.pose", 19, "list of 4 numbers"),
    ],
)
def test_errors_name_file_key_line_and_value(old, new, field, line, message):
    assert old in MINIMAL
    e = error(MINIMAL.replace(old, new, 1))
    assert message in e.message, str(e)
    if field is not None:
        assert e.field == field, str(e)
    assert e.line == line, str(e)
    assert str(e).startswith(f"model.yaml:{line}: ")


def test_error_shows_the_value():
    e = error(MINIMAL.replace("position: 0.001", "position: -2"))
    assert e.value == -2 and "goal.tolerance.position = -2: must be > 0" in str(e)
    e = error(MINIMAL.replace("hydroelastic: rigid}\nfix", "hydroelastic: soft}\nfix"))
    assert e.field == "part.material.hydroelastic" and e.value == "soft"


NAMED = MINIMAL.replace(
    "  vertices: [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]\n",
    "  vertices:\n"
    "    - {name: a, xy: [-0.01, -0.01]}\n"
    "    - {name: b, xy: [0.01, -0.01]}\n"
    "    - [0.01, 0.01]\n"
    "    - {name: d, xy: [-0.01, 0.01], description: back-left}\n"
    "  edges: [ab, {name: bc, description: right face}, null, {description: left}]\n",
)


def test_names_given_and_generated_mix():
    part = parse(NAMED).part
    assert [v.name for v in part.vertices] == ["a", "b", "peg.v3", "d"]
    assert [v.generated for v in part.vertices] == [False, False, True, False]
    assert part.vertices[3].description == "back-left"
    assert [e.name for e in part.edges] == ["ab", "bc", "peg.e3", "peg.e4"]
    assert part.edges[1].description == "right face" and part.edges[3].description == "left"


def test_duplicate_vertex_and_edge_names():
    e = error(NAMED.replace("{name: d,", "{name: a,"))
    assert e.field == "part.vertices[3]" and e.value == "a" and "also part.vertices[0]" in e.message
    e = error(NAMED.replace("edges: [ab,", "edges: [a,"))  # an edge named like a vertex
    assert e.field == "part.edges[0]" and e.value == "a" and e.line == 10


def test_edges_must_match_the_sides():
    e = error(NAMED.replace(", null, {description: left}]", "]"))
    assert e.field == "part.edges" and "a list of 4 edges" in e.message and e.line == 10


def test_part_must_be_convex():
    text = MINIMAL.replace(
        "[[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]",
        "[[-0.01, -0.01], [0.01, -0.01], [0.0, 0.0], [0.01, 0.01], [-0.01, 0.01]]",
    )
    e = error(text)
    assert e.field == "part" and "convex" in e.message


COMPLIANT = MINIMAL.replace(
    "  mass: 0.1\n",
    "  mass: 0.1\n"
    "  compliance: {vertices: [peg.v1, peg.v4], direction: [2.0, 0.0], stroke: 0.005,"
    " stiffness: 100.0, preload: 0.001}\n",
).replace("angle: 0.01}", "angle: 0.01, compression: 0.001}")


def test_compliance():
    part = parse(COMPLIANT).part
    c = part.compliance
    assert c.vertices == (0, 3) and c.direction == (1.0, 0.0)  # normalised
    assert (c.stroke, c.damping, c.mass) == (0.005, 0.0, None) and part.stroke == 0.005
    e = error(COMPLIANT.replace("[0.0, -0.05, 0.0, 0.0]", "[0.0, -0.05, 0.0, 0.006]"))
    assert e.field == "start.pose" and "[0, 0.005]" in e.message
    e = error(COMPLIANT.replace("peg.v4]", "peg.v9]"))
    assert e.field == "part.compliance.vertices[1]" and "no such part vertex" in e.message
    e = error(COMPLIANT.replace(", compression: 0.001}", "}"))
    assert e.field == "goal.tolerance.compression" and e.message == "missing key"
    e = error(COMPLIANT.replace("[2.0, 0.0]", "[0.0, 0.0]"))
    assert e.field == "part.compliance.direction"


# An L-shaped block (not convex) and its two pieces.
L_BLOCK = "[[0.0, 0.02], [0.04, 0.02], [0.04, 0.03], [0.01, 0.03], [0.01, 0.06], [0.0, 0.06]]"
L_TEXT = MINIMAL.replace("[[-0.05, 0.02], [0.05, 0.02], [0.05, 0.04], [-0.05, 0.04]]", L_BLOCK)
PIECES = (
    "    pieces:\n"
    "      foot: [[0.01, 0.02], [0.04, 0.02], [0.04, 0.03], [0.01, 0.03]]\n"
    "      post: [[0.0, 0.02], [0.01, 0.02], [0.01, 0.06], [0.0, 0.06]]\n"
)


def test_non_convex_fixture_needs_pieces_that_tile_it():
    e = error(L_TEXT)
    assert e.field == "fixtures[0].pieces" and "non-convex fixture" in e.message
    block = parse(L_TEXT.replace("workspace:", PIECES + "workspace:")).fixtures[0]
    assert [p.name for p in block.pieces] == ["foot", "post"]
    assert block.convex_vertices == (0, 1, 2, 4, 5)  # vertex 4 (0.01, 0.03) is concave
    short = PIECES.replace(
        "      post: [[0.0, 0.02], [0.01, 0.02], [0.01, 0.06], [0.0, 0.06]]\n", ""
    )
    e = error(L_TEXT.replace("workspace:", short + "workspace:"))
    assert e.field == "fixtures[0].pieces" and "tile" in e.message
    outside = PIECES.replace("[0.04, 0.02], [0.04, 0.03]", "[0.05, 0.02], [0.05, 0.03]")
    e = error(L_TEXT.replace("workspace:", outside + "workspace:"))
    assert e.field == "fixtures[0].pieces.foot[1]" and "outside" in e.message


def test_region():
    task = parse(MINIMAL + "region: {x: [-0.02, 0.02], y: [null, 0.01], yaw: [-1.0, 1.0]}\n")
    r = task.region
    assert r.x == (-0.02, 0.02) and r.y == (-math.inf, 0.01) and r.yaw == (-1.0, 1.0)
    assert r.contains((0.0, 0.0, 0.5)) and not r.contains((0.0, 0.0, 1.5))
    assert not r.contains((0.03, 0.0, 0.0)) and r.contains((0.0, -5.0, 0.0))
    spindle = load_task_model(bundled_task_model_path("spindle")).region
    assert spindle.x == (-0.12, 0.12) and spindle.y == (-math.inf, 0.08)
    assert spindle.yaw == (-math.pi / 2, math.pi / 2)


@pytest.mark.parametrize(
    ("region", "field", "message"),
    [
        ("{x: [0.02, -0.02]}", "region.x", "low must be less than high"),
        ("{x: [0.02]}", "region.x", "list [low, high] of two numbers or null"),
        ("{y: [null, yes]}", "region.y[1]", "must be a number"),
        ("{yaw: [null, 1.0]}", "region.yaw[0]", "must be a number"),
        ("{yaw: [-4.0, 4.0]}", "region.yaw", "at most 2π wide"),
        ("{z: [0, 1]}", "region.z", "unknown key (expected one of: x, y, yaw)"),
        ("{x: [0.01, 0.02]}", "goal.pose", "outside the region (x [0.01, 0.02], y [null, null]"),
    ],
)
def test_region_errors(region, field, message):
    e = error(MINIMAL + f"region: {region}\n")
    assert e.field == field and message in e.message, str(e)
    assert e.line == (21 if field == "goal.pose" else 23), str(e)


def test_file_errors():
    with pytest.raises(InputError, match="missing.yaml"):
        load_task_model("missing.yaml")
    e = error("version: 1\nname: [unclosed\n")
    assert "broken YAML" in e.message
    e = error("- just\n- a list\n")
    assert e.message == "must be a mapping"


@st.composite
def outlines(draw):
    """A convex polygon (points on a circle) and which of its vertices and edges the file
    names, with names drawn from a small alphabet so that some collide."""
    n = draw(st.integers(3, 9))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi - 0.1), min_size=n, max_size=n)))
    if any(b - a < 0.05 for a, b in zip(angles, angles[1:], strict=False)):
        angles = [2 * math.pi * k / n for k in range(n)]
    name = st.one_of(st.none(), st.sampled_from(["a", "b", "v1", "e1", "peg", "x_1"]))
    vnames = draw(st.lists(name, min_size=n, max_size=n))
    enames = draw(st.lists(name, min_size=n, max_size=n))
    return [(0.01 * math.cos(t), 0.01 * math.sin(t)) for t in angles], vnames, enames


@settings(max_examples=60, deadline=None)
@given(outlines())
def test_generated_names_are_unique_and_never_clash(outline):
    points, vnames, enames = outline
    vertices = "\n".join(
        f"    - {{xy: [{x!r}, {y!r}]" + (f", name: {v}}}" if v else "}")
        for (x, y), v in zip(points, vnames, strict=True)
    )
    edges = "[" + ", ".join(e if e else "null" for e in enames) + "]"
    text = MINIMAL.replace(
        "  vertices: [[-0.01, -0.01], [0.01, -0.01], [0.01, 0.01], [-0.01, 0.01]]\n",
        f"  vertices:\n{vertices}\n  edges: {edges}\n",
    )
    given_names = [v for v in vnames + enames if v]
    if len(set(given_names)) < len(given_names):
        with pytest.raises(InputError, match="duplicate name"):
            parse(text)
        return
    part = parse(text).part
    names = [v.name for v in part.vertices] + [e.name for e in part.edges]
    assert len(set(names)) == len(names)
    for item, wanted in zip([*part.vertices, *part.edges], vnames + enames, strict=True):
        assert item.generated == (wanted is None)
        assert item.name == wanted if wanted else not NAME_PATTERN.match(item.name)
