"""Plant builders of the spindle task, and the free-part plant of any task.

``MakeScorbotSpindlePlant``: the Scorbot ER-VII holds the spindle (weld or bushing grasp) above
the two supports. ``MakeFreePartPlant``: a task's part moves in the task plane on x, y, θ
joints driven by a hand (PD), for demonstrations by hand, above the task's fixtures
(:class:`~hds_pbd.plant.part_plant.TaskPlantModel`); ``MakeFreeSpindlePlant`` is the
spindle's. ``MakeSpindlePlantDiagram`` wraps either spindle plant with the sensors into a
diagram whose ports are named ``"<block>.<signal>"``.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    RoleAssign,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JointActuatorIndex,
    LinearBushingRollPitchYaw,
    PdControllerGains,
    PrismaticJoint,
    PrismaticSpring,
    RevoluteJoint,
    SpatialInertia,
)
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, MatrixGain

from hds_pbd.plant.config import DriveConfig, PlantScenario
from hds_pbd.plant.dimensions import DIMENSIONS, TaskDimensions
from hds_pbd.plant.kinematics import (
    grasp_offset_transform,
    scorbot_fk,
    solve_spindle_ik,
    world_from_base,
)
from hds_pbd.plant.model_files import MODEL_GENERATORS, MODEL_URLS, MakeParser, scorbot_sdf
from hds_pbd.plant.part_plant import TaskPlantModel, spindle_plant_model
from hds_pbd.plant.scorbot_task import part_in_tool, solve_part_ik, task_dimensions
from hds_pbd.plant.sensors import SpindlePoseSensor, SupportForceSensor

__all__ = [
    "ARM_INSTANCE",
    "DRIVE_INSTANCE",
    "HAND_INSTANCE",
    "AddSpindleSensors",
    "AddSpindleVisualization",
    "AddSupportForceSplit",
    "MakeFreePartPlant",
    "MakeFreeSpindlePlant",
    "MakeScorbotPartPlant",
    "MakeScorbotSpindlePlant",
    "MakeSpindlePlant",
    "MakeSpindlePlantDiagram",
    "initial_task_pose",
    "hold_desired_state",
]

ARM_INSTANCE = "scorbot_er7"
HAND_INSTANCE = "hand"
DRIVE_INSTANCE = "scorbot_er7_drive"
"""Model instance of the arm's lash and flex joints when :class:`DriveConfig` is on."""


def initial_task_pose(scenario: PlantScenario, dims: TaskDimensions = DIMENSIONS) -> np.ndarray:
    """Task-plane pose (x m, y m, θ rad, δ m) at t = 0, shape (4,)."""
    pose = scenario.initial_pose if scenario.initial_pose else dims.start_pose
    return np.asarray(pose, dtype=float).reshape(4)


def _add_model(parser, key: str, dims: TaskDimensions) -> list:
    """The model file from ``models/``; for other dimensions, the text generated from them."""
    if dims == DIMENSIONS:
        return parser.AddModels(url=MODEL_URLS[key])
    return parser.AddModelsFromString(MODEL_GENERATORS[key](dims), "sdf")


def _add_task_models(plant: MultibodyPlant, scene_graph: SceneGraph, model: TaskPlantModel) -> None:
    """Parse the part and fixtures of ``model`` into ``plant``; add the element's spring;
    scale their friction by ``model.friction_scale``."""
    parser = MakeParser(plant)
    instances = []
    for kind, value in model.sources:
        if kind == "url":
            instances += parser.AddModels(url=value)
        elif kind == "file":
            instances += parser.AddModels(value)
        elif kind == "sdf":
            instances += parser.AddModelsFromString(value, "sdf")
        else:
            raise ValueError(f"a model source is 'url', 'file' or 'sdf', got {kind!r}")
    if model.friction_scale != 1.0:
        _scale_friction(plant, scene_graph, instances, model.friction_scale)
    if model.slider is not None and model.spring is not None:
        stiffness, preload = model.spring
        slider = plant.GetJointByName(model.slider)
        plant.AddForceElement(PrismaticSpring(slider, -preload, stiffness))


def _scale_friction(
    plant: MultibodyPlant, scene_graph: SceneGraph, instances: list, scale: float
) -> None:
    """Multiply the Coulomb friction of every collision geometry of ``instances`` by
    ``scale`` (their proximity properties replaced in the plant's SceneGraph, before the
    plant is finalized; the contact solver reads friction from there)."""
    inspector = scene_graph.model_inspector()
    source = plant.get_source_id()
    for instance in instances:
        for index in plant.GetBodyIndices(instance):
            for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
                props = ProximityProperties(inspector.GetProximityProperties(gid))
                mu = props.GetProperty("material", "coulomb_friction")
                props.UpdateProperty(
                    "material",
                    "coulomb_friction",
                    CoulombFriction(mu.static_friction() * scale, mu.dynamic_friction() * scale),
                )
                scene_graph.AssignRole(source, gid, props, RoleAssign.kReplace)


def _add_drive_trains(
    plant: MultibodyPlant, arm, drive: DriveConfig, dims: TaskDimensions
) -> list[RevoluteJoint]:
    """Couple each ``drive{i}`` body (turned by the motor joint) to ``link{i}``.

    Per joint, in series: a lash joint ``<joint>_lash`` (free within ± backlash/2, SAP's
    limit constraint at the ends) and a flex joint ``<joint>_flex`` (damping on the joint,
    stiffness by a PD actuator of the drive instance held at zero deflection by the
    builder); a weld where the joint has neither. Both joint kinds belong to
    :data:`DRIVE_INSTANCE` (their child frames are), so the arm's own ports stay the
    motors'.

    Returns
    -------
    list of RevoluteJoint
        The flex joints, in the order of their actuators.
    """
    instance = plant.AddModelInstance(DRIVE_INSTANCE)
    identity = RigidTransform()
    radius = float(np.sqrt(drive.body_inertia / (0.4 * drive.body_mass)))
    inertia = SpatialInertia.SolidSphereWithMass(drive.body_mass, radius)
    flex_joints = []
    for i, spec in enumerate(dims.scorbot.joints):
        n = i + 1
        link = plant.GetBodyByName(f"link{n}", arm)
        band = float(drive.backlash[i]) if drive.backlash else 0.0
        stiffness = float(drive.stiffness[i]) if drive.stiffness else np.inf
        damping = float(drive.damping[i]) if drive.damping else 0.0
        parent = plant.GetBodyByName(f"drive{n}", arm).body_frame()
        if band > 0.0:
            if np.isfinite(stiffness):
                child = plant.AddRigidBody(f"gear{n}", instance, inertia).body_frame()
            else:
                child = plant.AddFrame(
                    FixedOffsetFrame(f"link{n}_lash", link.body_frame(), identity, instance)
                )
            lash = RevoluteJoint(f"{spec.name}_lash", parent, child, [0.0, 0.0, 1.0])
            lash.set_position_limits([-0.5 * band], [0.5 * band])
            plant.AddJoint(lash)
            parent = child
        if np.isfinite(stiffness):
            child = plant.AddFrame(
                FixedOffsetFrame(f"link{n}_flex", link.body_frame(), identity, instance)
            )
            flex = plant.AddJoint(
                RevoluteJoint(f"{spec.name}_flex", parent, child, [0.0, 0.0, 1.0], damping)
            )
            actuator = plant.AddJointActuator(f"{spec.name}_flex", flex)
            actuator.set_controller_gains(PdControllerGains(p=stiffness, d=0.0))
            flex_joints.append(flex)
        elif band == 0.0:
            plant.WeldFrames(parent, link.body_frame())
    return flex_joints


def _exclude_collisions(
    plant: MultibodyPlant, scene_graph: SceneGraph, bodies_a: list, bodies_b: list | None = None
) -> None:
    set_a = plant.CollectRegisteredGeometries(bodies_a)
    manager = scene_graph.collision_filter_manager()
    if bodies_b is None:
        manager.Apply(CollisionFilterDeclaration().ExcludeWithin(set_a))
    else:
        set_b = plant.CollectRegisteredGeometries(bodies_b)
        manager.Apply(CollisionFilterDeclaration().ExcludeBetween(set_a, set_b))


def _check_kind(scenario: PlantScenario, kind: str) -> None:
    scenario.validate()
    if scenario.kind != kind:
        raise ValueError(
            f"this builder makes a {kind!r} plant, the scenario says {scenario.kind!r}"
        )


def MakeScorbotSpindlePlant(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    dims: TaskDimensions = DIMENSIONS,
) -> tuple[MultibodyPlant, SceneGraph]:
    """Add the Scorbot holding the spindle, and the supports, to ``builder``.

    :func:`MakeScorbotPartPlant` of :func:`~hds_pbd.plant.part_plant.spindle_plant_model`
    (bodies ``spindle_tube``, ``spindle_cap``, joint ``spindle_cap_slider``).
    """
    return MakeScorbotPartPlant(scenario, builder, spindle_plant_model(dims), dims)


def MakeScorbotPartPlant(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    model: TaskPlantModel,
    dims: TaskDimensions = DIMENSIONS,
) -> tuple[MultibodyPlant, SceneGraph]:
    """Add the Scorbot holding a task's part, and the task's fixtures, to ``builder``.

    The arm's actuators run SAP's implicit PD (gains from ``scenario.arm``) toward the plant's
    desired-state input of model instance ``scorbot_er7``; with gravity compensation on, the
    arm's gravity torques are fed forward on its actuation input. The part is held at the
    model's grasp (:func:`~hds_pbd.plant.scorbot_task.part_in_tool`, off by
    ``scenario.grasp.offset``), the fingers ``model.finger_gap`` apart, the robot base and
    the task plane where the model puts them (:func:`~hds_pbd.plant.scorbot_task
    .task_dimensions`). Default positions put the part at ``scenario.initial_pose``, else
    the model's start pose (task frame). With ``scenario.drive`` on, every joint is a motor
    joint coupled to its link through backlash and compliance (:func:`_add_drive_trains`;
    the system ``"drive_flex_reference"`` holds the flex springs' zero).

    Parameters
    ----------
    scenario : PlantScenario
        ``kind`` must be ``"scorbot"``.
    builder : DiagramBuilder
        Receives the plant (named ``"plant"``), the scene graph and, with gravity
        compensation, the systems ``"gravity_compensation"`` and ``"gravity_selector"``.
    model : TaskPlantModel
        The task's part and fixtures (``read_task_directory(DIR).plant_model()``, or
        :func:`~hds_pbd.plant.part_plant.spindle_plant_model`).
    dims : TaskDimensions
        The arm's dimensions (its layout and finger gap are the model's).

    Returns
    -------
    tuple of (MultibodyPlant, SceneGraph)
        Finalized plant and its scene graph.
    """
    _check_kind(scenario, "scorbot")
    dims = task_dimensions(model, dims)
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = MakeParser(plant)
    drive = scenario.drive
    if drive.enabled:
        text = scorbot_sdf(dims, drive_bodies=(drive.body_mass, drive.body_inertia))
        (arm,) = parser.AddModelsFromString(text, "sdf")
    else:
        (arm,) = _add_model(parser, "scorbot", dims)
    _add_task_models(plant, scene_graph, model)
    flex_joints = _add_drive_trains(plant, arm, drive, dims) if drive.enabled else []
    X_W0 = RigidTransform(world_from_base(dims))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pedestal", arm), X_W0)
    tool = plant.GetFrameByName("tool", arm)
    body = plant.GetBodyByName(model.part_body)
    # The part where the gripper really holds it (the controller assumes part_in_tool).
    X_TP = part_in_tool(model)
    X_TS = RigidTransform(X_TP @ grasp_offset_transform(scenario.grasp.offset))
    if scenario.grasp.kind == "weld":
        plant.WeldFrames(tool, body.body_frame(), X_TS)
    else:
        g = scenario.grasp
        grasp = plant.AddFrame(FixedOffsetFrame("grasp", tool, X_TS))
        plant.AddForceElement(
            LinearBushingRollPitchYaw(
                grasp,
                body.body_frame(),
                np.asarray(g.torque_stiffness, dtype=float),
                np.asarray(g.torque_damping, dtype=float),
                np.full(3, g.force_stiffness),
                np.full(3, g.force_damping),
            )
        )
    actuators = [
        plant.get_joint_actuator(JointActuatorIndex(i))
        for i in range(plant.num_actuators())
        if plant.get_joint_actuator(JointActuatorIndex(i)).model_instance() == arm
    ]
    if len(actuators) != 5:
        raise RuntimeError(f"the Scorbot model has {len(actuators)} actuators, expected 5")
    for act, kp, kd in zip(actuators, scenario.arm.kp, scenario.arm.kd, strict=True):
        act.set_controller_gains(PdControllerGains(p=kp, d=kd))
    arm_bodies = [plant.GetBodyByName(f"link{i}", arm) for i in range(1, 6)]
    arm_bodies.append(plant.GetBodyByName("pedestal", arm))
    gripper = [plant.GetBodyByName(n, arm) for n in ("link4", "link5")]
    part = [body]
    if model.slider is not None:
        part.append(plant.GetJointByName(model.slider).child_body())
    _exclude_collisions(plant, scene_graph, arm_bodies)
    _exclude_collisions(plant, scene_graph, gripper, part)
    plant.Finalize()

    pose = np.asarray(
        scenario.initial_pose if scenario.initial_pose else model.start_pose, dtype=float
    ).reshape(4)
    q0 = solve_part_ik(model, pose, dims)
    plant.SetDefaultPositions(arm, q0)
    if model.slider is not None:
        plant.GetJointByName(model.slider).set_default_translation(pose[3])
    elif pose[3] != 0.0:
        raise ValueError(f"a rigid part has δ = 0, the initial pose says {pose[3]!r}")
    if scenario.grasp.kind == "bushing":
        X_WT = world_from_base(dims) @ scorbot_fk(q0, dims)
        X_WS = X_WT @ X_TP @ grasp_offset_transform(scenario.grasp.offset)
        plant.SetDefaultFloatingBaseBodyPose(body, RigidTransform(X_WS))

    if flex_joints:
        # The flex actuators' PD is the gear trains' spring: armed, at zero deflection.
        reference = builder.AddNamedSystem(
            "drive_flex_reference", ConstantVectorSource(np.zeros(2 * len(flex_joints)))
        )
        drive_instance = plant.GetModelInstanceByName(DRIVE_INSTANCE)
        builder.Connect(
            reference.get_output_port(), plant.get_desired_state_input_port(drive_instance)
        )

    if scenario.arm.gravity_compensation:
        gravity = builder.AddNamedSystem(
            "gravity_compensation",
            InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
        )
        select = np.zeros((5, plant.num_velocities()))
        for row, act in enumerate(actuators):
            select[row, act.joint().velocity_start()] = 1.0
        selector = builder.AddNamedSystem("gravity_selector", MatrixGain(select))
        builder.Connect(plant.get_state_output_port(), gravity.get_input_port_estimated_state())
        builder.Connect(gravity.get_output_port_generalized_force(), selector.get_input_port())
        builder.Connect(selector.get_output_port(), plant.get_actuation_input_port(arm))
    return plant, scene_graph


def MakeFreePartPlant(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    model: TaskPlantModel,
    initial_pose: np.ndarray | None = None,
) -> tuple[MultibodyPlant, SceneGraph]:
    """Add a task's part, free in the task plane, and its fixtures, to ``builder``.

    The part frame rides on a chain world → ``hand_x`` (prismatic x) → ``hand_y``
    (prismatic y) → ``hand_theta`` (revolute z) → weld, from the frame ``task_plane`` (the
    task frame at the task-plane height); the joint positions are the pose (x, y, θ) in the
    task frame and the element's slider, where the part has one, gives δ. The three joints
    are actuated (model instance ``hand``) with SAP's implicit PD toward the hand's desired
    state; leave that input unconnected to release the part (PD disarmed, actuation input
    applies).

    Parameters
    ----------
    scenario : PlantScenario
        ``kind`` must be ``"free_spindle"`` (the free-part plant; the hand's gains).
    builder : DiagramBuilder
        Receives the plant (named ``"plant"``) and the scene graph.
    model : TaskPlantModel
        The task's models and names.
    initial_pose : numpy.ndarray, shape (4,), optional
        (x m, y m, θ rad, δ m) at t = 0; default ``scenario.initial_pose``, else the
        model's start pose.

    Returns
    -------
    tuple of (MultibodyPlant, SceneGraph)
        Finalized plant and its scene graph.
    """
    _check_kind(scenario, "free_spindle")
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    _add_task_models(plant, scene_graph, model)
    hand = plant.AddModelInstance(HAND_INSTANCE)
    h = scenario.hand
    inertia = SpatialInertia.SolidSphereWithMass(h.carriage_mass, 0.01)
    cx = plant.AddRigidBody("hand_x_carriage", hand, inertia)
    cy = plant.AddRigidBody("hand_y_carriage", hand, inertia)
    ct = plant.AddRigidBody("hand_theta_carriage", hand, inertia)
    p_WT = [model.origin[0], model.origin[1], model.plane_height]
    X_WT = (
        RigidTransform(p_WT)
        if model.yaw == 0.0
        else RigidTransform(RotationMatrix.MakeZRotation(model.yaw), p_WT)
    )
    plane = plant.AddFrame(FixedOffsetFrame("task_plane", plant.world_frame(), X_WT))
    part = plant.GetBodyByName(model.part_body)
    joints = [
        plant.AddJoint(PrismaticJoint("hand_x", plane, cx.body_frame(), [1.0, 0.0, 0.0])),
        plant.AddJoint(PrismaticJoint("hand_y", cx.body_frame(), cy.body_frame(), [0.0, 1.0, 0.0])),
        plant.AddJoint(RevoluteJoint("hand_theta", cy.body_frame(), ct.body_frame(), [0, 0, 1.0])),
    ]
    # A joint belongs to its child's model instance: end the hand's chain on its own carriage
    # so that all three joints (and their actuators) are the hand's.
    plant.WeldFrames(ct.body_frame(), part.body_frame())
    for joint, kp, kd, limit in zip(joints, h.kp, h.kd, h.effort_limits, strict=True):
        act = plant.AddJointActuator(joint.name(), joint, limit)
        if kp > 0.0 or kd > 0.0:  # zero gains: a pure force (torque) actuator
            act.set_controller_gains(PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    if initial_pose is None:
        initial_pose = scenario.initial_pose if scenario.initial_pose else model.start_pose
    pose = np.asarray(initial_pose, dtype=float).reshape(4)
    for joint, value in zip(joints, pose[:3], strict=True):
        joint.set_default_positions([value])
    if model.slider is not None:
        plant.GetJointByName(model.slider).set_default_translation(pose[3])
    elif pose[3] != 0.0:
        raise ValueError(f"a rigid part has δ = 0, the initial pose says {pose[3]!r}")
    return plant, scene_graph


def MakeFreeSpindlePlant(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    dims: TaskDimensions = DIMENSIONS,
) -> tuple[MultibodyPlant, SceneGraph]:
    """Add the spindle, free in the task plane, and the supports, to ``builder``.

    :func:`MakeFreePartPlant` of :func:`~hds_pbd.plant.part_plant.spindle_plant_model`:
    the joints ``hand_x``, ``hand_y``, ``hand_theta`` carry the tube, the cap slider gives δ.

    Parameters
    ----------
    scenario : PlantScenario
        ``kind`` must be ``"free_spindle"``.
    builder : DiagramBuilder
        Receives the plant (named ``"plant"``) and the scene graph.

    Returns
    -------
    tuple of (MultibodyPlant, SceneGraph)
        Finalized plant and its scene graph.
    """
    _check_kind(scenario, "free_spindle")
    model = spindle_plant_model(dims)
    return MakeFreePartPlant(scenario, builder, model, initial_task_pose(scenario, dims))


def MakeSpindlePlant(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    dims: TaskDimensions = DIMENSIONS,
) -> tuple[MultibodyPlant, SceneGraph]:
    """:func:`MakeScorbotSpindlePlant` or :func:`MakeFreeSpindlePlant`, by ``scenario.kind``."""
    scenario.validate()
    if scenario.kind == "scorbot":
        return MakeScorbotSpindlePlant(scenario, builder, dims)
    return MakeFreeSpindlePlant(scenario, builder, dims)


def AddSpindleSensors(
    scenario: PlantScenario,
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    model: TaskPlantModel | None = None,
) -> tuple[SpindlePoseSensor, SupportForceSensor]:
    """Add and connect the part-pose sensor and the fixtures' load cells.

    Parameters
    ----------
    model : TaskPlantModel, optional
        The task whose part and load cells to sense; default the spindle's.

    Returns
    -------
    tuple of (SpindlePoseSensor, SupportForceSensor)
        Named ``"spindle_pose_sensor"`` and ``"support_force_sensor"``.
    """
    s = scenario.sensors
    names: dict = {}
    cells: dict = {}
    if model is not None:
        frame = model.task_frame
        names = dict(body=model.part_body, slider=model.slider, task_frame=frame)
        cells = dict(fixtures=model.load_cells, task_frame=frame)
    pose = builder.AddNamedSystem(
        "spindle_pose_sensor",
        SpindlePoseSensor(
            plant,
            np.asarray(s.pose_std),
            seed=s.seed,
            period=s.period,
            noise_block=s.noise_block,
            **names,
        ),
    )
    force = builder.AddNamedSystem(
        "support_force_sensor",
        SupportForceSensor(
            plant, s.force_std, seed=s.seed, period=s.period, noise_block=s.noise_block, **cells
        ),
    )
    builder.Connect(plant.get_body_poses_output_port(), pose.GetInputPort("body_poses"))
    builder.Connect(plant.get_state_output_port(), pose.GetInputPort("state"))
    builder.Connect(plant.get_reaction_forces_output_port(), force.GetInputPort("reaction_forces"))
    return pose, force


def AddSupportForceSplit(
    builder: DiagramBuilder, force: SupportForceSensor, n_cells: int = 2
) -> Demultiplexer:
    """Split the load cells' ``forces`` (2 n_cells,) into one (x, y) N reading per load cell
    (output k: the k-th; the spindle's left is 0, right 1), with Drake's ``Demultiplexer``
    (named ``"support_force_split"``).

    The same numbers as the sensor's own ``<fixture>_force`` ports, at one Python call per
    evaluation instead of n_cells + 1: what the closed loop reads.
    """
    split = builder.AddNamedSystem("support_force_split", Demultiplexer([2] * n_cells))
    builder.Connect(force.GetOutputPort("forces"), split.get_input_port(0))
    return split


def hold_desired_state(
    scenario: PlantScenario, pose: np.ndarray | None = None, dims: TaskDimensions = DIMENSIONS
) -> np.ndarray:
    """Desired state that holds the spindle at a task-plane pose (default: the initial pose).

    Returns
    -------
    numpy.ndarray
        Scorbot: (q, 0), shape (10,); free spindle: (x, y, θ, 0, 0, 0), shape (6,).
    """
    pose = initial_task_pose(scenario, dims) if pose is None else np.asarray(pose, dtype=float)
    if scenario.kind == "scorbot":
        q = solve_spindle_ik(pose[0], pose[1], pose[2], dims)
        return np.concatenate([q, np.zeros(5)])
    return np.concatenate([pose[:3], np.zeros(3)])


def AddSpindleVisualization(
    builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph, meshcat
) -> None:
    """Meshcat illustration of the scene and of contact forces (no LCM, works offline).

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat
        Note that ``DRAKE_ALLOW_NETWORK=none`` refuses to start Meshcat; ``meshcat`` alone
        allows it while keeping the package map offline.
    """
    MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
    )
    ContactVisualizer.AddToBuilder(
        builder, plant, meshcat, ContactVisualizerParams(newtons_per_meter=100.0)
    )


def MakeSpindlePlantDiagram(
    scenario: PlantScenario,
    *,
    meshcat=None,
    dims: TaskDimensions = DIMENSIONS,
) -> Diagram:
    """The plant with its sensors, as a diagram.

    Input ports
    -----------
    plant.desired_state
        Scorbot: arm (q, v), size 10; free spindle: hand (x, y, θ, ẋ, ẏ, θ̇), size 6.
        Unconnected, the PD is disarmed (free spindle: the spindle is let go).
    plant.actuation
        Free spindle (F_x N, F_y N, τ_θ N·m), size 3; Scorbot joint torques, size 5, only
        without gravity compensation (which owns the arm's actuation input otherwise).
        Added to the PD output while ``plant.desired_state`` is connected; with that input
        unconnected, the plant ignores this one too for PD-controlled actuators (measured
        with pydrake 1.51), so for pure force control set the hand's gains to zero.
        Unconnected, it reads zero.

    Output ports
    ------------
    sensors.spindle_pose (4)
        Measured (x m, y m, θ rad, δ m), with noise.
    sensors.left_force, sensors.right_force (2 each)
        Measured world (x, y) force on each support, N, with noise.
    truth.spindle_pose (4)
        Noise-free pose, for analysis only.
    plant.state, plant.contact_results, plant.reaction_forces, plant.body_poses
        The plant's own outputs.

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat, optional
        When given, :func:`AddSpindleVisualization` is applied.
    """
    builder = DiagramBuilder()
    plant, scene_graph = MakeSpindlePlant(scenario, builder, dims)
    pose, force = AddSpindleSensors(scenario, builder, plant)
    instance = plant.GetModelInstanceByName(
        ARM_INSTANCE if scenario.kind == "scorbot" else HAND_INSTANCE
    )
    builder.ExportInput(plant.get_desired_state_input_port(instance), "plant.desired_state")
    if scenario.kind == "free_spindle" or not scenario.arm.gravity_compensation:
        builder.ExportInput(plant.get_actuation_input_port(instance), "plant.actuation")
    split = AddSupportForceSplit(builder, force)
    builder.ExportOutput(pose.GetOutputPort("spindle_pose"), "sensors.spindle_pose")
    builder.ExportOutput(split.get_output_port(0), "sensors.left_force")
    builder.ExportOutput(split.get_output_port(1), "sensors.right_force")
    builder.ExportOutput(pose.GetOutputPort("true_pose"), "truth.spindle_pose")
    builder.ExportOutput(plant.get_state_output_port(), "plant.state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "plant.contact_results")
    builder.ExportOutput(plant.get_reaction_forces_output_port(), "plant.reaction_forces")
    builder.ExportOutput(plant.get_body_poses_output_port(), "plant.body_poses")
    if meshcat is not None:
        AddSpindleVisualization(builder, plant, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name(f"spindle_plant_{scenario.kind}")
    return diagram
