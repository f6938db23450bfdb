"""The plant from a task model: SDF models generated from the file, the free-part plant.

The spindle's generated models describe the bodies of the shipped files (compared after
parsing); the peg's free-part plant simulates: no contact at its start pose, its load
cell senses the push into the hole's bottom at its goal pose, the sensed pose is the
hand's pose in the task frame.
"""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.geometry import Convex
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import CalcSpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hds_pbd.demonstration.free_spindle import AddFreePart
from hds_pbd.errors import InputError
from hds_pbd.plant.config import load_plant_scenario
from hds_pbd.plant.model_files import MODEL_URLS, MakeParser
from hds_pbd.plant.part_plant import spindle_plant_model, task_plant_model
from hds_pbd.plant.task_sdf import FIXTURES_FILE, task_model_files, write_task_model_files
from hds_pbd.task_model import Vertex, bundled_task_model_path, load_task_model

# Shipped body → generated body of the spindle.
SPINDLE_BODIES = {
    "spindle_tube": "spindle_body",
    "spindle_cap": "spindle_element",
    "left_support": "left_support",
    "right_support": "right_support",
}


@pytest.fixture(scope="module")
def spindle_task():
    return load_task_model(bundled_task_model_path("spindle"))


@pytest.fixture(scope="module")
def peg_task():
    return load_task_model(bundled_task_model_path("peg_in_hole"))


def _parse(*, files=(), urls=()):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    parser = MakeParser(plant)
    for url in urls:
        parser.AddModels(url=url)
    for path in files:
        parser.AddModels(str(path))
    plant.Finalize()
    return plant, scene_graph


def _shape(shape):
    """A shape as (type, sizes) to compare."""
    name = type(shape).__name__
    if name == "Box":
        return name, (shape.width(), shape.depth(), shape.height())
    if name == "Cylinder":
        return name, (shape.radius(), shape.length())
    return name, ()


def _collisions(plant, scene_graph, body_name):
    inspector = scene_graph.model_inspector()
    body = plant.GetBodyByName(body_name)
    out = []
    for g in plant.GetCollisionGeometriesForBody(body):
        props = inspector.GetProximityProperties(g)
        friction = props.GetProperty("material", "coulomb_friction")
        hydro = {
            k: props.GetPropertyOrDefault("hydroelastic", k, None)
            for k in ("hydroelastic_modulus", "resolution_hint")
        }
        out.append(
            {
                "shape": _shape(inspector.GetShape(g)),
                "X_BG": inspector.GetPoseInFrame(g).GetAsMatrix4(),
                "mu": (friction.static_friction(), friction.dynamic_friction()),
                "tau": props.GetProperty("material", "relaxation_time"),
                "hc": props.GetProperty("material", "hunt_crossley_dissipation"),
                "hydro": hydro,
            }
        )
    return out


def test_spindle_models_from_its_task_model_describe_the_shipped_bodies(tmp_path, spindle_task):
    written = write_task_model_files(spindle_task, tmp_path)
    assert [p.name for p in written] == ["spindle.sdf", FIXTURES_FILE]  # boxes, no meshes
    shipped, sg_a = _parse(urls=[MODEL_URLS["spindle"], MODEL_URLS["supports"]])
    generated, sg_b = _parse(files=written)
    assert shipped.num_bodies() == generated.num_bodies() == 1 + len(SPINDLE_BODIES)
    context_a, context_b = shipped.CreateDefaultContext(), generated.CreateDefaultContext()
    for a_name, b_name in SPINDLE_BODIES.items():
        a, b = shipped.GetBodyByName(a_name), generated.GetBodyByName(b_name)
        assert a.default_mass() == b.default_mass(), a_name
        np.testing.assert_allclose(
            b.default_spatial_inertia().CopyToFullMatrix6(),
            a.default_spatial_inertia().CopyToFullMatrix6(),
            rtol=0,
            atol=1e-15,
            err_msg=a_name,
        )
        np.testing.assert_allclose(
            b.EvalPoseInWorld(context_b).GetAsMatrix4(),
            a.EvalPoseInWorld(context_a).GetAsMatrix4(),
            atol=1e-15,
            err_msg=a_name,
        )
        ca, cb = _collisions(shipped, sg_a, a_name), _collisions(generated, sg_b, b_name)
        assert len(ca) == len(cb) > 0, a_name
        for ga, gb in zip(ca, cb, strict=True):
            assert ga["shape"][0] == gb["shape"][0], a_name
            np.testing.assert_allclose(gb["shape"][1], ga["shape"][1], rtol=1e-14)
            np.testing.assert_allclose(gb["X_BG"], ga["X_BG"], atol=1e-15)
            assert (ga["mu"], ga["tau"], ga["hc"], ga["hydro"]) == (
                gb["mu"],
                gb["tau"],
                gb["hc"],
                gb["hydro"],
            ), a_name
    slider_a = shipped.GetJointByName("spindle_cap_slider")
    slider_b = generated.GetJointByName("spindle_element_slider")
    for get in ("position_lower_limits", "position_upper_limits", "translation_axis"):
        np.testing.assert_array_equal(getattr(slider_b, get)(), getattr(slider_a, get)())
    np.testing.assert_array_equal(slider_b.default_damping_vector(), [2.0])
    for side in ("left", "right"):
        assert generated.GetJointByName(f"{side}_support_weld").type_name() == "weld"
    # The spring comes from the model file as the shipped plant's from the dimensions.
    model = task_plant_model(spindle_task, tmp_path)
    assert model.spring == spindle_plant_model().spring == (150.0, 0.005)
    assert (model.load_cells, model.slider) == (("left", "right"), "spindle_element_slider")


def test_peg_models_hold_convex_pieces_with_their_materials(tmp_path, peg_task):
    files = task_model_files(peg_task)
    assert list(files) == ["peg.sdf", FIXTURES_FILE, "block_left.obj", "block_right.obj"]
    assert files == task_model_files(peg_task)  # deterministic
    write_task_model_files(peg_task, tmp_path)
    plant, scene_graph = _parse(files=[tmp_path / "peg.sdf", tmp_path / FIXTURES_FILE])
    peg = _collisions(plant, scene_graph, "peg_body")
    assert [g["shape"] for g in peg] == [("Box", (0.06, 0.02, 0.02))]
    assert peg[0]["hydro"] == {"hydroelastic_modulus": 5.0e6, "resolution_hint": 0.002}
    assert peg[0]["mu"] == (0.3, 0.3)
    block = _collisions(plant, scene_graph, "block_support")
    assert [g["shape"][0] for g in block] == ["Convex", "Convex", "Box"]
    assert all(g["hydro"]["hydroelastic_modulus"] is None for g in block)  # rigid
    assert plant.GetBodyByName("peg_body").default_mass() == 0.05
    assert plant.GetJointByName("block_support_weld").type_name() == "weld"
    # The hydroelastic margin of the file's materials, on the part and on every piece.
    assert peg_task.part.material.hydroelastic_margin == 0.0005
    assert files["peg.sdf"].count("<drake:hydroelastic_margin>0.0005<") == 1
    assert files[FIXTURES_FILE].count("<drake:hydroelastic_margin>0.0005<") == 3
    inspector = scene_graph.model_inspector()
    for body in ("peg_body", "block_support"):
        for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body)):
            props = inspector.GetProximityProperties(g)
            assert props.GetProperty("hydroelastic", "margin") == 0.0005, body


def test_a_non_rectangular_part_has_the_inertia_of_its_prism(tmp_path, peg_task):
    # A pentagon (the peg with a bevelled tip corner): a convex mesh, and its inertia that
    # of the prism, as Drake computes it from the mesh.
    outline = [(-0.03, -0.01), (0.03, -0.01), (0.03, 0.004), (0.024, 0.01), (-0.03, 0.01)]
    part = dc.replace(
        peg_task.part, vertices=tuple(Vertex(f"v{i}", p) for i, p in enumerate(outline))
    )
    task = dc.replace(peg_task, part=part)
    write_task_model_files(task, tmp_path)
    plant, _ = _parse(files=[tmp_path / "peg.sdf", tmp_path / FIXTURES_FILE])
    M = plant.GetBodyByName("peg_body").default_spatial_inertia()
    volume = 0.02 * (0.06 * 0.02 - 0.5 * 0.006 * 0.006)
    expected = CalcSpatialInertia(Convex(str(tmp_path / "peg_body.obj")), 0.05 / volume)
    assert M.get_mass() == pytest.approx(0.05)
    np.testing.assert_allclose(M.get_com(), expected.get_com(), atol=1e-12)
    np.testing.assert_allclose(
        M.CalcRotationalInertia().CopyToFullMatrix3(),
        expected.CalcRotationalInertia().CopyToFullMatrix3(),
        rtol=1e-9,
        atol=1e-14,
    )


def test_a_model_that_makes_no_plant_is_refused_at_its_key(peg_task, spindle_task):
    low = dc.replace(peg_task, fixtures=(dc.replace(peg_task.fixtures[0], height=0.105),))
    with pytest.raises(InputError, match="lower than the part's top") as e:
        task_model_files(low)
    assert e.value.field == "fixtures[0].height" and e.value.line is not None
    c = dc.replace(spindle_task.part.compliance, overlap_margin=0.07)
    bad = dc.replace(spindle_task, part=dc.replace(spindle_task.part, compliance=c))
    with pytest.raises(InputError, match="between the stroke") as e:
        task_model_files(bad)
    assert e.value.field == "part.compliance.overlap_margin"


def _simulate(scenario, model, pose, target, duration):
    """The free part held by the hand from ``pose`` toward ``target`` for ``duration`` s."""
    builder = DiagramBuilder()
    free = AddFreePart(scenario, builder, model)
    source = builder.AddSystem(ConstantVectorSource(np.concatenate([target[:3], np.zeros(3)])))
    builder.Connect(source.get_output_port(), free.plant.get_desired_state_input_port(free.hand))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = free.plant.GetMyContextFromRoot(context)
    free.plant.SetPositions(plant_context, free.hand, np.asarray(pose[:3], dtype=float))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(duration)
    sensors = free.force_sensor.GetMyContextFromRoot(context)
    return {
        "force": free.force_sensor.GetOutputPort("block_force").Eval(sensors),
        "forces": free.force_sensor.GetOutputPort("forces").Eval(sensors),
        "pose": free.pose_sensor.GetOutputPort("spindle_pose").Eval(
            free.pose_sensor.GetMyContextFromRoot(context)
        ),
        "hand": free.plant.GetPositions(plant_context, free.hand),
        "contacts": free.plant.get_contact_results_output_port()
        .Eval(plant_context)
        .num_hydroelastic_contacts(),
        "ports": free.logged_ports(),
    }


@pytest.mark.parametrize("workspace", [None, ((0.1, 0.2), 0.3)], ids=["world", "moved"])
def test_the_peg_free_plant_senses_its_poses_and_the_push_into_the_hole(
    tmp_path, peg_task, workspace
):
    task = peg_task
    if workspace is not None:  # the task frame moved and turned in world: readings in it
        origin, yaw = workspace
        task = dc.replace(task, workspace=dc.replace(task.workspace, origin=origin, yaw=yaw))
    write_task_model_files(task, tmp_path)
    model = task_plant_model(task, tmp_path)
    assert (model.load_cells, model.slider, model.spring) == (("block",), None, None)
    scenario = load_plant_scenario("free_spindle_exact")  # noise-free sensors
    start, goal = np.array(task.start), np.array(task.goal.pose)

    # (a) At the start pose, in front of the block: no contact, no force.
    at_start = _simulate(scenario, model, start, start, 0.1)
    assert at_start["contacts"] == 0
    np.testing.assert_array_equal(at_start["force"], [0.0, 0.0])
    np.testing.assert_allclose(at_start["pose"], start, atol=1e-9)  # (c)
    assert {"f_block", "tf_block", "pose", "true_pose"} <= set(at_start["ports"])

    # (b) At the goal, tip on the hole's bottom, the hand's PD (2000 N/m) pushing 2 mm
    # deeper: the block's load cell reads the push, +y (into the hole), about 4 N less the
    # compliant peg's few µm of penetration.
    at_goal = _simulate(scenario, model, goal, goal + [0.0, 0.002, 0.0, 0.0], 0.3)
    # The bottom, and the hole's walls 0.5 mm away: within the model's hydroelastic margin
    # they are contacts too, at no force (the load cell reads the push alone, below).
    assert at_goal["contacts"] >= 1
    fx, fy = at_goal["force"]
    assert 3.8 < fy < 4.0 and abs(fx) < 0.05, at_goal["force"]
    np.testing.assert_array_equal(at_goal["forces"], at_goal["force"])
    # (c) The sensed pose is the peg's pose in the task frame: the hand's joints.
    np.testing.assert_allclose(at_goal["pose"][:3], at_goal["hand"], atol=1e-12)
    assert at_goal["pose"][3] == 0.0
    np.testing.assert_allclose(at_goal["pose"][:3], goal[:3], atol=1e-4)
