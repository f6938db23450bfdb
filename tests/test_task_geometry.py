"""TaskGeometry built from a task model: the spindle file against the plant's dimensions and
the shipped formation catalogue, and a small task that is not the spindle."""

import math

import numpy as np
import pytest

from hds_pbd.contact.formations import enumerate_formations, load_spindle_catalogue
from hds_pbd.contact.geometry import (
    HEAD_VERTICES,
    SPINDLE_EDGES,
    SPINDLE_VERTICES,
    TaskGeometry,
    constraint_dof,
    natural_key,
    spindle_task_model,
)
from hds_pbd.plant.dimensions import DIMENSIONS
from hds_pbd.task_model import bundled_task_model_path, load_task_model, parse_task_model

SPINDLE = load_task_model(bundled_task_model_path("spindle"))
G = TaskGeometry(SPINDLE)
SP, SU = DIMENSIONS.spindle, DIMENSIONS.supports


def reference_supports():
    """The supports' edges and corners as the code built them from the plant's dimensions
    before the task model existed: (number, side, p0, p1, normal) and (letter, side, p)."""
    edges, corners = [], []
    for k, side in enumerate(("left", "right")):
        s = SU.sign(side)
        inner, floor = 0.5 * SU.gap, 0.5 * SU.gap + SU.rebate_depth
        outer = 0.5 * SU.gap + SU.thickness
        y1, y2, y3 = SU.lip, SU.lip + SU.rebate_width, SU.depth
        pts = [(outer, 0), (inner, 0), (inner, y1), (floor, y1), (floor, y2), (inner, y2)]
        pts += [(inner, y3), (outer, y3)]
        w = [np.array([s * x, y]) for x, y in pts]
        for i in range(8):
            p0, p1 = w[i], w[(i + 1) % 8]
            t = (p1 - p0) / np.linalg.norm(p1 - p0)
            n = np.array([-t[1], t[0]]) * (-1 if s < 0 else 1)
            edges.append((8 * k + i + 1, side, p0, p1, n))
        for i, (x, y) in enumerate([(inner, 0), (inner, y1), (inner, y2), (inner, y3)]):
            corners.append(("ABCDEFGHIJKL"[6 * k + i], side, np.array([s * x, y])))
        for i, (x, y) in enumerate([(outer, y3), (outer, 0)]):
            corners.append(("ABCDEFGHIJKL"[6 * k + 4 + i], side, np.array([s * x, y])))
    return edges, corners


def test_spindle_geometry_equals_the_dimensions():
    edges, corners = reference_supports()
    assert [e.label for e in G.edges] == [str(n) for n, *_ in edges]
    for (number, side, p0, p1, n), e in zip(edges, G.edges, strict=True):
        assert (e.number, e.side) == (number, side)
        np.testing.assert_allclose([e.p0, e.p1, e.normal], [p0, p1, n], rtol=0, atol=1e-12)
    assert [(v.letter, v.side) for v in G.vertices] == [(c, s) for c, s, _ in corners]
    for (_, _, p), v in zip(corners, G.vertices, strict=True):
        np.testing.assert_allclose(v.p, p, rtol=0, atol=1e-12)
    h, r = SP.half_length, SP.radius
    np.testing.assert_allclose(
        G.spindle_vertices(np.array([0.0, 0.0, 0.0, 0.01])),
        [[-h + 0.01, -r], [h, -r], [h, r], [-h + 0.01, r]],
        rtol=0,
        atol=1e-12,
    )
    assert (G.part_vertices, G.part_edges, G.head_vertices) == (
        SPINDLE_VERTICES,
        SPINDLE_EDGES,
        HEAD_VERTICES,
    )
    assert (G.radius, G.half_length, G.cap_travel) == (SP.radius, SP.half_length, SP.cap_travel)
    assert G.friction == min(SP.friction, SU.friction)
    labels = [p.label for p in G.primitives]
    assert len(labels) == 4 * 16 + 12 * 4 and labels[:2] == ["a-1", "a-2"]
    assert labels[64:68] == ["A-ab", "A-bc", "A-cd", "A-da"] and labels[-1] == "L-da"
    head = {p.label for p in G.primitives if p.involves_head}
    assert head == {f"{v}-{n}" for v in "ad" for n in range(1, 17)} | {
        f"{w}-da" for w in "ABCDEFGHIJKL"
    }
    # The solid blocks: the same penetration as the plant's boxes give.
    q_inside = np.array([-0.135 + h - 0.03 - 0.002, SU.rebate_center_y, 0, 0.03])
    assert G.penetration(q_inside) == pytest.approx(0.002, abs=1e-12)
    assert TaskGeometry().task is spindle_task_model()  # the default is the bundled file


def test_spindle_file_agrees_with_the_plant_dimensions():
    """What the plant still reads from dimensions.py, the file says too."""
    part, (left, right) = SPINDLE.part, SPINDLE.fixtures
    c, m = part.compliance, part.material
    assert (c.stroke, c.stiffness, c.preload, c.damping) == (
        SP.cap_travel,
        SP.spring_stiffness,
        SP.spring_preload,
        SP.cap_damping,
    )
    assert (c.mass, c.length, c.overlap_margin, part.mass) == (
        SP.cap_mass,
        SP.cap_length,
        SP.tube_head_margin,
        SP.tube_mass,
    )
    assert (m.friction, m.hydroelastic_modulus, m.resolution_hint) == (
        SP.friction,
        SP.hydroelastic_modulus,
        SP.resolution_hint,
    )
    assert (m.relaxation_time, m.hunt_crossley_dissipation) == (
        SP.relaxation_time,
        SP.hunt_crossley_dissipation,
    )
    for f in (left, right):
        assert (f.height, f.mass, f.material.friction) == (SU.height, SU.mass, SU.friction)
        boxes = SU.boxes(f.name)
        assert [p.name for p in f.pieces] == list(boxes)
        for piece, box in zip(f.pieces, boxes.values(), strict=True):
            np.testing.assert_allclose(piece.points, box.corners(), rtol=0, atol=1e-12)
    layout, w = DIMENSIONS.layout, SPINDLE.workspace
    assert (w.plane_height, w.robot_base_xy) == (layout.spindle_height, layout.robot_base_xy)
    assert w.robot_base_yaw == layout.robot_base_yaw
    assert SPINDLE.grasp.finger_gap == DIMENSIONS.scorbot.finger_gap
    assert SPINDLE.start == DIMENSIONS.start_pose
    np.testing.assert_allclose(SPINDLE.goal.pose, DIMENSIONS.goal_pose, rtol=0, atol=1e-12)


def test_shipped_catalogue_holds_under_the_file_geometry():
    """Every shipped formation's witness is in that formation, with that dof, when the
    geometry comes from the file (ids and dofs as they are)."""
    cat = load_spindle_catalogue()
    assert len(cat.formations) >= 84
    for f in cat.formations:
        q = np.array(f.witness)
        found = sorted(G.primitives[i].label for i in np.flatnonzero(G.active(q, 1e-5)))
        assert found == sorted(f.primitives), f.id
        assert constraint_dof(G, q, f.primitives) == f.dof, f.id
        assert G.penetration(q) <= 1e-5


def test_a_fresh_enumeration_agrees_with_the_shipped_catalogue():
    """A small enumeration (4 seeds per primitive, some 10 s; the shipped one took 200):
    every formation it finds is in the shipped catalogue, with the same dof."""
    small = enumerate_formations(G, n_seeds=4, seed=1)
    shipped = {f.label: f for f in load_spindle_catalogue().formations}
    assert len(small.formations) >= 20
    for f in small.formations:
        assert f.label in shipped, f.label
        assert f.dof == shipped[f.label].dof, f.label
        if f.label != "seated":
            assert f.primitives == shipped[f.label].primitives


SQUARE = """\
version: 1
name: square
part:
  name: peg
  vertices:
    - {name: a, xy: [-0.01, -0.01]}
    - {name: b, xy: [0.01, -0.01]}
    - {name: c, xy: [0.01, 0.01]}
    - {name: d, xy: [-0.01, 0.01]}
  edges: [ab, bc, cd, da]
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
  pose: [0.0, 0.01, 0.0, 0.0]
  tolerance: {position: 0.001, angle: 0.01}
"""


def test_a_rigid_square_on_a_block():
    g = TaskGeometry(parse_task_model(SQUARE, "square.yaml"))
    assert [e.label for e in g.edges] == ["block.e1", "block.e2", "block.e3", "block.e4"]
    assert [v.letter for v in g.vertices] == ["block.v1", "block.v2", "block.v3", "block.v4"]
    assert len(g.primitives) == 4 * 4 + 4 * 4 and g.cap_travel == 0.0
    assert not any(p.involves_head for p in g.primitives)
    np.testing.assert_allclose(g.edges[0].normal, [0, -1], atol=1e-15)  # the front face
    # Level, 5 mm in front of the block: c and d are 5 mm from edge 1, at s = 0.6 and 0.4.
    q = np.array([0.0, 0.005, 0.0, 0.0])
    d, s = g.distances(q)
    for label, dist, along in (("c-block.e1", 0.005, 0.6), ("d-block.e1", 0.005, 0.4)):
        assert d[g.index[label]] == pytest.approx(dist) and s[g.index[label]] == pytest.approx(
            along
        )
    ds, _ = g.distances_linear(q)
    np.testing.assert_allclose(ds[0], d, atol=1e-14)
    # Face to face on the goal: two primitives, y and θ fixed, x free.
    q = np.array(g.goal_pose)
    on = sorted(g.primitives[i].label for i in np.flatnonzero(g.active(q, 1e-9)))
    # A rigid part has 3 task dof (δ is not one of them: its Jacobian column is zero).
    assert on == ["c-block.e1", "d-block.e1"] and constraint_dof(g, q, on, task_dof=3) == 1
    assert g.penetration(q) == pytest.approx(0.0, abs=1e-15)
    assert g.penetration(q + [0.0, 0.001, 0.0, 0.0]) == pytest.approx(0.001)
    turned = np.array([0.0, 0.0, math.pi / 4, 0.0])
    assert 0.01 * math.sqrt(2) < 0.02 and g.penetration(turned) == 0.0  # the corner stays clear
    assert natural_key("9") < natural_key("10") < natural_key("block.e2")


def test_shipped_peg_in_hole_loads_and_its_geometry_builds():
    task = load_task_model(bundled_task_model_path("peg_in_hole"))
    assert task.part.compliance is None and task.goal.compression_tolerance is None
    (block,) = task.fixtures
    assert [p.name for p in block.pieces] == ["left", "right", "base"]
    g = TaskGeometry(task)
    assert len(g.edges) == 10 and len(g.vertices) == 8 and len(g.primitives) == 4 * 10 + 8 * 4
    assert [e.label for e in g.edges][:4] == ["block.e8", "block.e9", "block.e10", "bottom"]
    assert {v.letter for v in g.vertices} >= {"mouth_left", "lip_left", "lip_right"}
    walls = {e.label: e for e in g.edges}
    assert walls["wall_left"].p0[0] - walls["wall_right"].p0[0] == pytest.approx(-0.021)
    np.testing.assert_allclose(walls["wall_left"].normal, [1, 0], atol=1e-15)  # into the hole
    # On the goal: the tip's two corners on the bottom, 0.5 mm clear of either wall.
    q = np.array(task.goal.pose)
    on = sorted(g.primitives[i].label for i in np.flatnonzero(g.active(q, 1e-9)))
    assert on == ["b-bottom", "c-bottom"] and constraint_dof(g, q, on, task_dof=3) == 1
    assert g.penetration(q) == pytest.approx(0.0, abs=1e-15)
    assert g.penetration(q + [0.001, 0, 0, 0]) == pytest.approx(0.0005)  # into the right wall
    # Tip corner c in the middle of the left chamfer.
    q = np.array([-0.0015, -0.029, math.pi / 2, 0.0])
    on = sorted(g.primitives[i].label for i in np.flatnonzero(g.active(q, 1e-9)))
    assert on == ["c-chamfer_left"] and g.penetration(q) == pytest.approx(0.0, abs=1e-12)
    start = np.array(task.start)
    assert not g.active(start, 1e-3).any() and g.penetration(start) == 0.0
