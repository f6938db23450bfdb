"""The Scorbot station of a built task other than the spindle: the peg in hole held by the
arm, its sensors, the Process Monitor and the ground truth per load cell."""

import dataclasses as dc
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hds_pbd.contact.formations import NO_CONTACT_ID
from hds_pbd.contact.task_build import build_task
from hds_pbd.control.command import TaskCommand
from hds_pbd.plant.config import load_plant_scenario
from hds_pbd.station.task_station import MakeTaskStationDiagram, load_task_station
from hds_pbd.task_model import bundled_task_model_path

PEG = bundled_task_model_path("peg_in_hole")


@pytest.fixture(scope="module")
def peg(tmp_path_factory):
    """The peg's task station, built with 2 seed poses per primitive (about 2 s)."""
    directory = tmp_path_factory.mktemp("peg")
    build_task(PEG, directory, n_seeds=2, seed=0)
    return load_task_station(directory)


def _run(peg, velocity, until, after_touch=None):
    """Simulate the peg's station under a constant task velocity (m/s, m/s, rad/s); sample
    every 10 ms until ``until`` s, or ``after_touch`` s after the block's load cell first
    reads more than 1 N."""
    scenario = load_plant_scenario("scorbot_weld")
    diagram, handles = MakeTaskStationDiagram(scenario, peg, TaskCommand(velocity=velocity))
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    samples = []
    touched = None
    for t in np.arange(0.01, until + 1e-9, 0.01):
        simulator.AdvanceTo(t)
        results = diagram.GetOutputPort("plant.contact_results").Eval(context)
        true_pose = diagram.GetOutputPort("truth.spindle_pose").Eval(context)
        sample = {
            "t": t,
            "pose": diagram.GetOutputPort("sensors.spindle_pose").Eval(context).copy(),
            "true_pose": true_pose.copy(),
            "force": diagram.GetOutputPort("sensors.block_force").Eval(context).copy(),
            "contacts": results.num_hydroelastic_contacts() + results.num_point_pair_contacts(),
            "monitor": diagram.GetOutputPort("monitor.formation").Eval(context),
            "truth": handles.truth.formation(true_pose, results),
            "loaded": handles.truth.loaded_sides(results),
        }
        samples.append(sample)
        if touched is None and np.linalg.norm(sample["force"]) > 1.0:
            touched = t
        if after_touch is not None and touched is not None and t >= touched + after_touch:
            break
    return samples, handles


def test_the_peg_station_has_the_blocks_load_cell_ports(peg):
    assert peg.load_cells == ("block",)
    scenario = load_plant_scenario("scorbot_weld")
    diagram, handles = MakeTaskStationDiagram(scenario, peg)
    outputs = {diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())}
    assert {"sensors.spindle_pose", "sensors.block_force", "monitor.formation"} <= outputs
    assert "sensors.left_force" not in outputs
    monitor_inputs = [
        handles.monitor.get_input_port(i).get_name()
        for i in range(handles.monitor.num_input_ports())
    ]
    assert monitor_inputs == ["spindle_pose", "block_force"]
    assert diagram.GetInputPort("controller.command").get_name() == "controller.command"


def test_the_arm_holds_the_peg_at_its_start_pose_clear_of_the_block(peg):
    samples, _ = _run(peg, (0.0, 0.0, 0.0), 0.5)
    start = np.array(peg.plant_model.start_pose)
    assert all(s["contacts"] == 0 for s in samples)
    # The scenario's load-cell noise (σ = 0.05 N) only.
    assert max(np.abs(s["force"]).max() for s in samples) < 0.3
    last = samples[-1]
    # The arm's hold: the true pose within 0.1 mm, 1 mrad of the start; the sensed pose
    # (the part's pose through the arm's kinematics, plus the scenario's noise) near it.
    np.testing.assert_allclose(last["true_pose"][:2], start[:2], atol=1e-4)
    assert abs(last["true_pose"][2] - start[2]) < 1e-3 and last["true_pose"][3] == 0.0
    np.testing.assert_allclose(last["pose"][:2], start[:2], atol=3e-3)
    assert {s["monitor"] for s in samples} == {NO_CONTACT_ID}
    assert {s["truth"] for s in samples} == {NO_CONTACT_ID}


def test_the_peg_pushed_in_along_y_meets_the_block(peg):
    # From 15 mm in front at 20 mm/s: the tip's corner 13 mm right of the hole's centre line
    # meets the block about 0.75 s in; stop once its load cell reads a clear push.
    samples, _ = _run(peg, (0.0, 0.02, 0.0), 1.4, after_touch=0.1)
    touching = [s for s in samples if np.linalg.norm(s["force"]) > 1.0]
    assert touching, [np.round(s["force"], 3) for s in samples[-5:]]
    last = samples[-1]
    assert last["contacts"] >= 1 and last["loaded"] == ["block"]
    assert last["truth"] != NO_CONTACT_ID and last["monitor"] == last["truth"]
    assert 0.6 < touching[0]["t"] < 1.0, touching[0]["t"]
    # Before the touch both read no contact.
    before = [s for s in samples if s["t"] < touching[0]["t"] - 0.05]
    assert {s["truth"] for s in before} == {s["monitor"] for s in before} == {NO_CONTACT_ID}


def test_a_task_station_refuses_a_plant_scenario_without_the_arm(peg):
    with pytest.raises(ValueError, match="scorbot"):
        MakeTaskStationDiagram(dc.replace(load_plant_scenario("free_spindle_exact")), peg)


def test_the_fingers_clear_the_block_with_the_peg_seated(peg):
    # The grasp point 22 mm behind the peg's centre: with the tip on the hole's bottom the
    # fingers stand 2 mm in front of the block (at 15 mm they were 5 mm inside it).
    from pydrake.systems.framework import DiagramBuilder

    from hds_pbd.plant.builders import MakeScorbotPartPlant

    goal = list(peg.geometry.task.goal.pose)
    scenario = dc.replace(load_plant_scenario("scorbot_weld"), initial_pose=goal)
    builder = DiagramBuilder()
    plant, scene_graph = MakeScorbotPartPlant(scenario, builder, peg.plant_model)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    X_WP = plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("peg_body"))
    np.testing.assert_allclose(X_WP.translation(), [goal[0], goal[1], 0.10], atol=1e-12)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    gripper = plant.GetBodyByName("link5", plant.GetModelInstanceByName("scorbot_er7"))
    block = plant.GetBodyByName("block_support")
    distances = [
        query.ComputeSignedDistancePairClosestPoints(a, b).distance
        for a in plant.GetCollisionGeometriesForBody(gripper)
        for b in plant.GetCollisionGeometriesForBody(block)
    ]
    assert min(distances) == pytest.approx(0.002, abs=1e-6)


@pytest.mark.parametrize(
    ("origin", "yaw", "grasp_yaw"), [((0.0, 0.0), 0.0, 0.0), ((0.02, 0.05), 0.3, -0.4)]
)
def test_the_part_ik_puts_the_held_part_at_its_task_frame_pose(peg, origin, yaw, grasp_yaw):
    import math

    from hds_pbd.plant.kinematics import scorbot_fk, world_from_base
    from hds_pbd.plant.scorbot_task import part_in_tool, solve_part_ik, task_dimensions

    model = dc.replace(peg.plant_model, origin=origin, yaw=yaw, grasp_yaw=grasp_yaw)
    dims = task_dimensions(model)
    assert dims.scorbot.finger_gap == 0.020 and dims.layout.spindle_height == 0.10
    pose = np.array([0.004, -0.03, 1.4, 0.0])
    q = solve_part_ik(model, pose, dims)
    X_WP = world_from_base(dims) @ scorbot_fk(q, dims) @ part_in_tool(model)
    c, s = math.cos(yaw), math.sin(yaw)
    p_W = np.array(origin) + [c * pose[0] - s * pose[1], s * pose[0] + c * pose[1]]
    np.testing.assert_allclose(X_WP[:2, 3], p_W, atol=1e-12)
    assert X_WP[2, 3] == pytest.approx(0.10, abs=1e-12)
    assert math.atan2(X_WP[1, 0], X_WP[0, 0]) == pytest.approx(pose[2] + yaw, abs=1e-12)
    np.testing.assert_allclose(X_WP[:3, 2], [0.0, 0.0, 1.0], atol=1e-12)  # level, z up


def test_the_monitor_and_the_truth_name_their_load_cells():
    from hds_pbd.systems.process_monitor import ProcessMonitor

    monitor = ProcessMonitor(load_cells=("block",))
    names = [monitor.get_input_port(i).get_name() for i in range(monitor.num_input_ports())]
    assert names == ["spindle_pose", "block_force"]
    spindle = ProcessMonitor()
    names = [spindle.get_input_port(i).get_name() for i in range(spindle.num_input_ports())]
    assert names == ["spindle_pose", "left_force", "right_force"]
    with pytest.raises(ValueError, match="distinct non-empty"):
        ProcessMonitor(load_cells=("block", "block"))


def test_the_controller_refuses_a_turned_task_frame(peg):
    from hds_pbd.systems.hybrid_controller import HybridForceVelocityController

    turned = dc.replace(peg.plant_model, yaw=0.3)
    with pytest.raises(ValueError, match=r"workspace.yaw = 0.3: the controller needs"):
        HybridForceVelocityController(task=turned)
    controller = HybridForceVelocityController(task=peg.plant_model)
    names = [controller.get_input_port(i).get_name() for i in range(controller.num_input_ports())]
    assert names == ["scorbot_state", "block_force", "command"]


def _peg_scenario(**overrides):
    from hds_pbd.station.scenario import load_scenario

    return load_scenario("default", **{"monitor": "geometric", "localise": False, **overrides})


def test_the_execution_diagram_takes_a_task_directory(peg):
    # The loop on the peg with a stand-in plan (no contact -> seated, no demonstrated
    # commands): it builds, the monitor and the truth read the block's load cell, and for
    # 0.1 s the peg stays clear of the block.
    import networkx as nx

    from hds_pbd.planner import Planner
    from hds_pbd.station.execution import MakeExecutionDiagram

    graph = nx.DiGraph()
    graph.add_edge(NO_CONTACT_ID, "1", cost=1.0)
    diagram, handles = MakeExecutionDiagram(
        _peg_scenario(), Planner(graph, "1"), {}, task=peg.directory
    )
    logger_inputs = [
        handles.logger.get_input_port(i).get_name() for i in range(handles.logger.num_input_ports())
    ]
    assert logger_inputs == ["formation", "spindle_pose", "block_force"]
    robot_outputs = {
        handles.robot.get_output_port(i).get_name() for i in range(handles.robot.num_output_ports())
    }
    assert "sensors.block_force" in robot_outputs and "sensors.left_force" not in robot_outputs
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.1)
    context = simulator.get_context()
    robot = handles.robot.GetMyContextFromRoot(context)
    true_pose = handles.robot.GetOutputPort("truth.spindle_pose").Eval(robot)
    results = handles.robot.GetOutputPort("plant.contact_results").Eval(robot)
    np.testing.assert_allclose(true_pose[:2], peg.plant_model.start_pose[:2], atol=2e-3)
    assert handles.truth.formation(true_pose, results) == NO_CONTACT_ID
    monitor = handles.monitor.GetMyContextFromRoot(context)
    assert handles.monitor.GetOutputPort("formation").Eval(monitor) == NO_CONTACT_ID


def test_the_support_localiser_reads_a_tasks_load_cells(peg):
    import networkx as nx

    from hds_pbd.contact.localisation import SupportOffsetEstimator
    from hds_pbd.planner import Planner
    from hds_pbd.station.execution import MakeExecutionDiagram

    graph = nx.DiGraph()
    graph.add_edge(NO_CONTACT_ID, "1", cost=1.0)
    _, handles = MakeExecutionDiagram(
        _peg_scenario(localise=True), Planner(graph, "1"), {}, task=peg
    )
    localiser = handles.localiser
    names = [localiser.get_input_port(i).get_name() for i in range(localiser.num_input_ports())]
    assert names == ["spindle_pose", "block_force", "formation"]
    # Seated, pressed 3 N on the bottom, the pose sensed 1.5 mm short of it: the block is
    # found 1.5 mm nearer (less the 0.4 mm a loaded contact is expected to sink).
    estimator = SupportOffsetEstimator(peg.catalogue, peg.geometry)
    estimate = estimator.initial()
    for _ in range(400):
        estimate = estimator.update(
            estimate, [0.0, 0.0085, math.pi / 2, 0.0], "1", [0.0, 3.0], 0.005
        )
    assert estimate.used == 400
    assert estimate.offset[1] == pytest.approx(-0.0019, abs=3e-4)
    assert abs(estimate.offset[0]) < 3e-4
    # Unloaded, the bottom says nothing.
    assert estimator.measurement([0.0, 0.0085, math.pi / 2, 0.0], "1", [0.0, 0.1]) is None
    with pytest.raises(ValueError, match="2 per load cell"):
        estimator.measurement([0.0, 0.0085, math.pi / 2, 0.0], "1", [0.0, 3.0, 0.0, 0.0])


def test_a_perturbation_moves_the_tasks_world_not_the_controllers_model(peg):
    from pydrake.systems.framework import DiagramBuilder

    from hds_pbd.plant.builders import MakeScorbotPartPlant
    from hds_pbd.station.perturbations import Perturbation, perturbed_task_model

    model = peg.plant_model
    assert perturbed_task_model(model, Perturbation()) is model
    p = Perturbation(friction_scale=1.5, spring_scale=1.2, support_offset=(0.002, -0.001))
    moved = perturbed_task_model(model, p)
    assert moved.spring is None and model.spring is None  # the peg is rigid
    assert moved.friction_scale == 1.5 and model.friction_scale == 1.0
    (bx, by), yaw = model.robot_base
    # The task frame is not turned: the base moves by minus the offset, as it is.
    assert moved.robot_base == ((bx - 0.002, by + 0.001), yaw)
    frictions = {}
    for name, m in (("nominal", model), ("moved", moved)):
        builder = DiagramBuilder()
        scenario = load_plant_scenario("scorbot_weld")
        plant, scene_graph = MakeScorbotPartPlant(scenario, builder, m)
        inspector = scene_graph.model_inspector()
        body = plant.GetBodyByName(m.part_body)
        (gid, *_) = plant.GetCollisionGeometriesForBody(body)
        mu = inspector.GetProximityProperties(gid).GetProperty("material", "coulomb_friction")
        frictions[name] = (mu.static_friction(), mu.dynamic_friction())
    assert frictions["nominal"] == pytest.approx((0.3, 0.3))
    assert frictions["moved"] == pytest.approx((0.45, 0.45))


def test_a_rigid_part_is_held_pressed_into_the_goal_formation(peg):
    # The peg's goal, both tip corners on the hole's bottom: the contacts push the block
    # along +y, so the frame turns by 90 degrees and its x axis presses 2 N along it.
    from hds_pbd.control.dec_policy import RELEASE, DecParams, DecPolicy, DecState
    from hds_pbd.control.synthesis import press_command
    from hds_pbd.station.execution import RIGID_GOAL_PRESS_N, _goal_press

    goal = peg.catalogue.by_id("1")
    assert goal.primitives == ("b-bottom", "c-bottom")
    command = press_command(peg.catalogue, "1", 2.0, geometry=peg.geometry)
    assert command.selection == (0, 1, 1)
    assert command.frame_yaw == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(command.force, (2.0, 0.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(command.velocity, (0.0, 0.0, 0.0), atol=0)
    assert _goal_press(peg) == RIGID_GOAL_PRESS_N == 4.0
    assert _goal_press(None) == 0.0  # the spindle's spring settles it: let go
    params = DecParams(period_s=0.01, goal_press=2.0)
    policy = DecPolicy({}, peg.catalogue, params, geometry=peg.geometry)
    held = policy.step(DecState(), 0.0, "1", ("1",), None)
    assert held.command == command and held.command is not RELEASE
    released = DecPolicy({}, peg.catalogue, DecParams(period_s=0.01), geometry=peg.geometry)
    assert released.step(DecState(), 0.0, "1", ("1",), None).command is RELEASE
