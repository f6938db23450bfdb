"""The 2-D task geometry and the contact formations: hand-built poses with known formations."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.contact.formations import (
    NO_CONTACT_ID,
    SEATED_ID,
    catalogue_from_json,
    catalogue_to_json,
    enumerate_formations,
    keep_ids,
    load_spindle_catalogue,
    spindle_task_path,
    with_neighbour_events,
)
from hds_pbd.contact.geometry import TaskGeometry, constraint_dof
from hds_pbd.plant.dimensions import DIMENSIONS
from hds_pbd.task import load_task

G = TaskGeometry()
SP, SU = DIMENSIONS.spindle, DIMENSIONS.supports
FLOOR = 0.5 * SU.gap + SU.rebate_depth  # |x| of the rebate floors: 0.135 m


def active(q, tol=1e-6):
    return sorted(G.primitives[i].label for i in np.flatnonzero(G.active(np.array(q), tol)))


def test_numbering_and_normals():
    assert len(G.edges) == 16 and len(G.vertices) == 12 and len(G.primitives) == 112
    floor_left, floor_right = G.edges[3], G.edges[11]
    assert floor_left.number == 4 and floor_left.name == "rebate floor"
    np.testing.assert_allclose(floor_left.p0, [-FLOOR, SU.lip])
    np.testing.assert_allclose(floor_left.normal, [1, 0], atol=1e-12)  # into the rebate
    np.testing.assert_allclose(floor_right.normal, [-1, 0], atol=1e-12)
    np.testing.assert_allclose(G.edges[0].normal, [0, -1], atol=1e-12)  # front edge: to -y
    assert G.vertices[6].letter == "G" and G.vertices[6].name == "front-inner corner"
    np.testing.assert_allclose(G.vertices[6].p, [SU.gap / 2, 0.0])


def test_seated_goal_pose():
    q = np.array(DIMENSIONS.goal_pose)
    assert active(q) == ["a-4", "b-12", "c-12", "d-4"]
    assert bool(G.seated(q)) and G.penetration(q) == pytest.approx(0.0, abs=1e-12)
    # x of head and tail fixed, rotation fixed by two vertices on each floor: y stays free.
    assert constraint_dof(G, q, active(q)) == 1
    assert q[3] == pytest.approx(SP.free_length - 2 * FLOOR)


def test_head_in_left_rebate():
    # Head face flush on the left rebate floor, spindle level, tail free between supports.
    delta = 0.030
    x = -FLOOR + SP.half_length - delta
    q = np.array([x, SU.rebate_center_y, 0.0, delta])
    assert active(q) == ["a-4", "d-4"]
    assert constraint_dof(G, q, active(q)) == 2  # y and delta-with-x are left
    tilted = q + [0, 0, -0.05, 0]  # clockwise: a leads, d lifts off the floor
    tilted[0] += -FLOOR - G.spindle_vertices(tilted)[0, 0]  # a back on the floor
    assert active(tilted) == ["a-4"] and constraint_dof(G, tilted, ["a-4"]) == 3


def test_side_on_the_right_support_corner():
    # The spindle's front side rests on the right support's front-inner corner G.
    theta = 0.3
    q = np.array([0.0, 0.0, theta, 0.0])
    _, _, normals = G.spindle_edges(q)
    corner = G.vertices[6].p
    p0 = G.spindle_vertices(q)[0]  # a, start of edge ab
    q[:2] += corner - p0 - 0.5 * (G.spindle_vertices(q)[1] - p0)  # corner at ab's middle
    assert active(q) == ["G-ab"]
    assert constraint_dof(G, q, ["G-ab"]) == 3
    n, t = G.force_directions(q, "G-ab")
    np.testing.assert_allclose(n, normals[0])  # the spindle pushes the corner outward
    assert abs(float(n @ t)) < 1e-12


def test_penetration_and_distances_agree():
    rng = np.random.default_rng(3)
    q = rng.uniform([-0.1, -0.05, -1.0, 0.0], [0.1, 0.08, 1.0, 0.04], size=(50, 4))
    d, s = G.distances(q)
    for k in range(10):
        d1, s1, _ = G.distances_one(q[k])
        np.testing.assert_allclose(d1, d[k])
        np.testing.assert_allclose(s1, s[k])
    q_inside = np.array([-FLOOR + SP.half_length - 0.03 - 0.002, SU.rebate_center_y, 0, 0.03])
    assert G.penetration(q_inside) == pytest.approx(0.002)


def test_distances_stacked_is_distances_one():
    rng = np.random.default_rng(4)
    for q in rng.uniform([-0.1, -0.05, -1.0, 0.0], [0.1, 0.08, 1.0, 0.04], size=(20, 4)):
        d, s, normals = G.distances_one(q)
        ds, normals_t = G.distances_stacked(tuple(q))
        assert ds.shape == (2, len(G.primitives)) and normals_t.shape == (2, 4)
        np.testing.assert_array_equal(ds, [d, s])
        np.testing.assert_array_equal(normals_t.T, normals)
        _, _, edge_normals = G.spindle_edges(q)
        np.testing.assert_allclose(normals, edge_normals, atol=1e-12)


def test_distances_linear_matches_distances_one():
    rng = np.random.default_rng(5)
    poses = rng.uniform([-0.1, -0.05, -np.pi, 0.0], [0.1, 0.08, np.pi, SP.cap_travel], (200, 4))
    for q in [*poses, np.array(DIMENSIONS.goal_pose), np.array(DIMENSIONS.start_pose)]:
        d, s, normals = G.distances_one(q)
        ds, angles = G.distances_linear(q)
        np.testing.assert_allclose(ds[0], d, rtol=0, atol=1e-14)
        np.testing.assert_allclose(ds[1], s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.cos(angles), normals[:, 0], atol=1e-14)
        np.testing.assert_allclose(np.sin(angles), normals[:, 1], atol=1e-14)


def test_shipped_catalogue_is_consistent():
    cat = load_spindle_catalogue()
    ids = [f.id for f in cat.formations]
    assert ids[:2] == [SEATED_ID, NO_CONTACT_ID] and len(set(ids)) == len(ids)
    assert len(cat.formations) >= 84
    for f in cat.formations:
        q = np.array(f.witness)
        if f.id == NO_CONTACT_ID:
            assert active(q, 1e-5) == [] and f.dof == 4
            continue
        assert active(q, 1e-5) == sorted(f.primitives), f.label
        assert G.penetration(q) <= 1e-5
        assert constraint_dof(G, q, f.primitives) == f.dof
        assert f.label == ("seated" if f.id == SEATED_ID else "+".join(sorted(f.primitives)))
    by_id = {f.id: f for f in cat.formations}
    for a, b in cat.events:
        assert (b, a) in cat.events
        small, big = sorted((by_id[a], by_id[b]), key=lambda f: len(f.primitives))
        if SEATED_ID not in (a, b):
            assert set(small.primitives) < set(big.primitives)
    assert catalogue_from_json(catalogue_to_json(cat)) == cat
    task = load_task(spindle_task_path())
    assert (task.start, task.goal, len(task.states)) == (NO_CONTACT_ID, SEATED_ID, len(ids))
    assert set(task.transitions) == set(cat.events)
    assert task.dof("61") == by_id["61"].dof


@pytest.fixture(scope="module")
def small():
    return enumerate_formations(n_seeds=4, seed=1)


def test_enumeration_is_deterministic_and_valid(small):
    again = enumerate_formations(n_seeds=4, seed=1)
    assert [f.label for f in small.formations] == [f.label for f in again.formations]
    assert small.formations[0].label == "seated" and small.formations[1].label == "no contact"
    for f in small.formations[2:]:
        q = np.array(f.witness)
        assert active(q, 1e-5) == sorted(f.primitives)
        assert G.penetration(q) <= 1e-5
    assert math.isfinite(small.tol)


REFERENCE = Path(__file__).resolve().parent / "data" / "spindle_formations_4_seeds_seed_1.json"


def test_enumeration_is_bit_identical_to_the_reference(small):
    """The spindle's enumeration from its task model (region, yaw range, goal tolerance)
    gives, bit for bit, what the code gave when all three were the spindle's own constants
    (the reference was written by that code: ``enumerate_formations(n_seeds=4, seed=1)``).
    The same holds at 200 seeds (seed 0), 800 (seed 3) and 1500 (seed 5):
    docs/results/task_build.md."""
    assert catalogue_to_json(small) == json.loads(REFERENCE.read_text())


def test_the_goal_rule_gives_the_shipped_seated_state():
    """Every member of the shipped seated state touches both rebate floors (the faces the
    goal pose touches) at a pose within the goal's tolerance; no other shipped formation
    touches both floors, so the rule can add none."""
    from hds_pbd.contact.formations import Projector, _features

    cat = load_spindle_catalogue()
    seated = cat.by_id(SEATED_ID)
    faces = _features(G, active(G.goal_pose, 1e-5))
    assert faces == {"4", "12"}
    proj = Projector(G, cat.tol)
    w = np.array(seated.witness)
    nudges = [w + d for d in ([0, 0, 0.005, 0], [0, 0, -0.005, 0], [0, 0, 0.014, 0])]
    for member in seated.members:
        assert faces <= _features(G, member), member
        rows = [G.index[label] for label in member]
        poses = [proj.project(q, rows) for q in nudges]
        mine = [q for q in poses if q is not None and active(q, cat.tol) == list(member)]
        assert mine and all(bool(G.at_goal(q)) for q in mine), member
    for f in cat.formations:
        if f.id != SEATED_ID:
            assert not faces <= _features(G, f.primitives), f.label


def test_keep_ids_merges_and_keeps_known_ids(small):
    shipped = load_spindle_catalogue()
    merged = keep_ids(small, shipped)
    old = {f.label: f.id for f in shipped.formations}
    top = max(int(i) for i in old.values())
    for f in merged.formations:
        assert f.id == old[f.label] if f.label in old else int(f.id) > top
    assert len({f.id for f in merged.formations}) == len(merged.formations)
    labels = {f.label for f in merged.formations}
    assert labels == set(old) | {f.label for f in small.formations}
    ids = {f.id for f in merged.formations}
    assert set(shipped.events) <= set(merged.events)
    assert all(a in ids and b in ids for a, b in merged.events)


def test_neighbour_events_join_every_pair_one_primitive_apart():
    from hds_pbd.contact.formations import Formation, FormationCatalogue

    def f(fid, prims):
        label = "+".join(prims) or "no contact"
        return Formation(id=fid, primitives=prims, label=label, dof=0, witness=(0.0,) * 4)

    # 2: none; 3: a-4; 4: a-4+d-5; 5: d-5; 6: a-4+b-12+d-5 (two apart from 3, one from 4).
    cat = FormationCatalogue(
        formations=(
            f("2", ()),
            f("3", ("a-4",)),
            f("4", ("a-4", "d-5")),
            f("5", ("d-5",)),
            f("6", ("a-4", "b-12", "d-5")),
        ),
        events=(("2", "3"), ("3", "2")),
    )
    out = with_neighbour_events(cat)
    one_way = {("2", "3"), ("2", "5"), ("3", "4"), ("5", "4"), ("4", "6")}
    assert set(out.events) == one_way | {(b, a) for a, b in one_way}
    assert out.formations == cat.formations
    # On the shipped catalogue: a superset of its events, with no formation left isolated.
    shipped = load_spindle_catalogue()
    full = with_neighbour_events(shipped)
    assert set(shipped.events) < set(full.events)
    assert {a for a, _ in full.events} == {f.id for f in shipped.formations}
