"""The contact layer of a built task other than the spindle: load cells, the geometric
monitor and the ground-truth labeller on the peg in hole."""

import math

import numpy as np
import pytest

from hds_pbd.contact.formations import NO_CONTACT_ID, SEATED_ID, load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.labelling import FormationLabeller
from hds_pbd.contact.monitor_api import run_monitor
from hds_pbd.contact.monitors import make_monitor
from hds_pbd.contact.task_build import build_task
from hds_pbd.contact.task_contact import load_catalogue, load_task_contact
from hds_pbd.errors import InputError
from hds_pbd.task_model import bundled_task_model_path, parse_task_model

PEG = bundled_task_model_path("peg_in_hole")


@pytest.fixture(scope="module")
def peg(tmp_path_factory):
    """The peg's task directory, built with 2 seed poses per primitive (about 2 s)."""
    directory = tmp_path_factory.mktemp("peg")
    build_task(PEG, directory, n_seeds=2, seed=0)
    return load_task_contact(directory)


def _noise(geometry):
    sensors = geometry.task.sensors
    return {"pose_std": list(sensors.pose_std), "force_std": sensors.force_std}


def test_load_cells_in_the_models_order(peg):
    spindle = TaskGeometry()
    assert spindle.load_cells == ("left", "right")
    assert [spindle.load_cells[c] for c in spindle.primitive_cells] == [
        p.side for p in spindle.primitives
    ]
    assert {p.load_cell for p in spindle.primitives} == {"left", "right"}
    g = peg.geometry
    assert g.fixtures == g.load_cells == ("block",)
    assert set(g.primitive_cells.tolist()) == {0}
    assert {p.load_cell for p in g.primitives} == {"block"}
    # Without its load cell the block's contacts reach no force sensor.
    text = PEG.read_text().replace("load_cell: true", "load_cell: false")
    unsensed = TaskGeometry(parse_task_model(text, "unsensed.yaml"))
    assert unsensed.load_cells == () and set(unsensed.primitive_cells.tolist()) == {-1}
    assert {p.load_cell for p in unsensed.primitives} == {None}


def test_labeller_reads_the_goal_by_the_blocks_load_cell(peg):
    lab = FormationLabeller(peg.catalogue, peg.geometry)
    goal = np.array(peg.geometry.task.goal.pose)  # the tip (b, c) on the hole's bottom
    assert lab.primitives(goal, ["block"]) == {"b-bottom", "c-bottom"}
    assert lab.label(goal, ["block"]) == SEATED_ID
    assert lab.label(goal + [0.0, 0.001, 0.0, 0.0], ["block"]) == SEATED_ID  # 1 mm sunk in
    assert lab.label(goal, []) == NO_CONTACT_ID  # touching, but the block carries no load
    start = np.array(peg.geometry.task.start)  # 15 mm in front of the block
    assert lab.label(start, ["block"]) == lab.label(start, []) == NO_CONTACT_ID
    assert lab.labels(np.array([goal, goal, start]), np.array([[True], [False], [True]])) == [
        SEATED_ID,
        NO_CONTACT_ID,
        NO_CONTACT_ID,
    ]
    with pytest.raises(ValueError, match="'left': not a fixture of the peg_in_hole task"):
        lab.label(goal, ["left"])
    with pytest.raises(ValueError, match=r"expected \(1, 1\) \(one column per load cell: block"):
        lab.labels(goal[None], np.ones((1, 2), bool))


def test_geometric_monitor_reads_the_goal_on_a_noisy_series(peg):
    g, cat = peg.geometry, peg.catalogue
    monitor = make_monitor("geometric", _noise(g), geometry=g, catalogue=cat)
    sensors = g.task.sensors
    rng = np.random.default_rng(3)
    n_free, n_seated = 50, 300
    # Clear of the block with no force, then at the goal's witness pushing 5 N into the
    # bottom (its outward normal -y: the peg pushes the block along +y).
    witness = np.array(cat.by_id(SEATED_ID).witness)
    bottom = g.edges[g.primitives[g.index["b-bottom"]].edge]
    np.testing.assert_allclose(bottom.normal, [0.0, -1.0], atol=1e-12)
    poses = np.vstack([np.tile(g.task.start, (n_free, 1)), np.tile(witness, (n_seated, 1))])
    poses += rng.normal(0.0, sensors.pose_std, poses.shape)
    push = -5.0 * bottom.normal
    forces = np.vstack([np.zeros((n_free, 2)), np.tile(push, (n_seated, 1))])
    forces += rng.normal(0.0, sensors.force_std, forces.shape)
    labels = run_monitor(monitor, np.arange(n_free + n_seated) * 1e-3, poses, forces, onset=False)
    assert set(labels[:n_free]) == {NO_CONTACT_ID}
    changes = [k for k in range(1, len(labels)) if labels[k] != labels[k - 1]]
    assert [labels[k] for k in changes] == [SEATED_ID]
    assert n_free <= changes[0] < n_free + 60
    # One sample: clear with no force is no contact; a chamfer contact pushed along its
    # normal is that contact, and the same pose without force is none.
    assert monitor.best(np.array(g.task.start), np.zeros(2)) == NO_CONTACT_ID
    chamfer = next(f for f in cat.formations if f.label == "b-chamfer_left")
    q = np.array(chamfer.witness)
    normal, _ = g.force_directions(q, "b-chamfer_left")
    np.testing.assert_allclose(normal, [-math.sqrt(0.5), math.sqrt(0.5)], atol=1e-12)
    assert monitor.best(q, 4.0 * normal) == chamfer.id
    assert monitor.best(q, np.zeros(2)) == NO_CONTACT_ID


def test_a_fixture_without_a_load_cell_is_judged_by_pose_alone(peg):
    text = PEG.read_text().replace("load_cell: true", "load_cell: false")
    g = TaskGeometry(parse_task_model(text, "unsensed.yaml"))
    goal, start = np.array(g.task.goal.pose), np.array(g.task.start)
    lab = FormationLabeller(peg.catalogue, g)
    assert lab.label(goal, []) == lab.label(goal, ["block"]) == SEATED_ID
    assert lab.labels(goal[None], np.zeros((1, 0), bool)) == [SEATED_ID]
    monitor = make_monitor("geometric", _noise(g), geometry=g, catalogue=peg.catalogue)
    assert monitor.best(goal, np.zeros(0)) == SEATED_ID  # no forces to read: shape (0,)
    assert monitor.best(start, np.zeros(0)) == NO_CONTACT_ID


def test_another_tasks_monitor_needs_its_own_catalogue(peg, tmp_path):
    g = peg.geometry
    with pytest.raises(InputError, match="needs its formation catalogue"):
        make_monitor("geometric", geometry=g)
    with pytest.raises(InputError, match="needs its formation catalogue"):
        FormationLabeller(geometry=g)
    with pytest.raises(InputError, match="primitive 'a-3' is not one of the peg_in_hole"):
        make_monitor("geometric", geometry=g, catalogue=load_spindle_catalogue())
    # The shipped weights are the spindle's: another task's geometry is refused.
    with pytest.raises(InputError, match="trained on the spindle task, not 'peg_in_hole'"):
        make_monitor("learned", geometry=g, catalogue=peg.catalogue)
    bad = tmp_path / "formations.json"
    bad.write_text('{"formations": [\n')
    with pytest.raises(InputError, match=r"formations.json: line 2: not JSON"):
        load_catalogue(bad)
    bad.write_text('{"formations": []}\n')
    with pytest.raises(InputError, match=r"formations.json: not a formation catalogue"):
        load_catalogue(bad)
