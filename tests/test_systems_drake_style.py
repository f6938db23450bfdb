"""One Drake-style unit test per LeafSystem of :mod:`hds_pbd.systems` and the plant's sensors:
a template to copy.

Each test does what Drake's own system tests do, without a diagram or a simulator:

1. build the system and ``CreateDefaultContext()``;
2. ``FixValue`` every input port;
3. run the framework's own calls: ``ExecuteInitializationEvents``, then a forced update
   (``CalcForcedUnrestrictedUpdate`` into a scratch state, applied with
   ``SetStateAndParametersFrom``, as the simulator would; or ``ExecuteForcedEvents``);
4. ``Eval`` the output ports and assert numbers.

A stateless system (an output that is a function of its inputs or of time) has steps 1, 2
and 4 only.
"""

from importlib.resources import files

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import DiagramBuilder

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.control.command import TaskCommand
from hds_pbd.costs import disposition
from hds_pbd.demos import load_demonstrations
from hds_pbd.examples import example_files
from hds_pbd.plant import DIMENSIONS, load_plant_scenario, solve_spindle_ik
from hds_pbd.plant.builders import MakeSpindlePlant
from hds_pbd.plant.sensors import SpindlePoseSensor, SupportForceSensor
from hds_pbd.recording import load_recording
from hds_pbd.systems import (
    HOLD,
    ContactEventLogger,
    ContactStateReplay,
    DiscreteEventController,
    EventPathPlanner,
    GroundTruthFormation,
    HybridForceVelocityController,
    ProcessMonitor,
    SupportLocaliser,
    TaskCommandSchedule,
)
from hds_pbd.systems.periods import CONTROLLER_PERIOD_S, HDS_PERIOD_S
from hds_pbd.task import load_task


def forced_unrestricted_update(system, context) -> None:
    """One forced unrestricted update of ``system``, applied to ``context``."""
    scratch = context.Clone()
    system.CalcForcedUnrestrictedUpdate(context, scratch.get_mutable_state())
    context.SetStateAndParametersFrom(scratch)


@pytest.fixture(scope="module")
def contact_sample():
    """A sensed sample of a bundled demonstration 0.2 s into formation 12, and that id."""
    rec = load_recording(str(files("hds_pbd") / "data" / "demonstrations" / "demo1.csv"))
    truth = np.asarray(rec.truth)
    k = int(np.flatnonzero(truth == "12")[0]) + 40
    assert truth[k] == "12"
    return rec.poses[k], rec.forces[k], "12"


def test_process_monitor(contact_sample):
    _, _, formation = contact_sample
    rec = load_recording(str(files("hds_pbd") / "data" / "demonstrations" / "demo1.csv"))
    entered = int(np.flatnonzero(np.asarray(rec.truth) == formation)[0])
    system = ProcessMonitor()
    context = system.CreateDefaultContext()
    system.GetInputPort("spindle_pose").FixValue(context, np.array(DIMENSIONS.start_pose))
    system.GetInputPort("left_force").FixValue(context, np.zeros(2))
    system.GetInputPort("right_force").FixValue(context, np.zeros(2))
    system.ExecuteInitializationEvents(context)
    assert system.GetOutputPort("formation").Eval(context) == "2"  # no contact
    # The demonstration's samples up to 0.2 s into its first contact, one forced update
    # each (the recording's 5 ms is the monitor's period): the monitor confirms the new
    # formation over a few samples (its hysteresis), and only it.
    for k in range(entered + 40):
        context.SetTime(float(rec.times[k]))
        system.GetInputPort("spindle_pose").FixValue(context, rec.poses[k])
        system.GetInputPort("left_force").FixValue(context, rec.forces[k][:2])
        system.GetInputPort("right_force").FixValue(context, rec.forces[k][2:])
        forced_unrestricted_update(system, context)
        if k == entered:
            assert system.GetOutputPort("formation").Eval(context) == "2"  # not yet sure
    assert system.GetOutputPort("formation").Eval(context) == formation
    ((t, source, target),) = system.GetOutputPort("events").Eval(context)
    assert (source, target) == ("2", formation)
    assert rec.times[entered] <= t <= rec.times[entered] + 10 * HDS_PERIOD_S


def test_ground_truth_formation(free_spindle):
    plant = free_spindle[0]
    system = GroundTruthFormation(plant)  # stateless
    context = system.CreateDefaultContext()
    system.GetInputPort("true_pose").FixValue(context, np.array(DIMENSIONS.start_pose))
    system.GetInputPort("contact_results").FixValue(context, AbstractValue.Make(ContactResults()))
    assert system.GetOutputPort("formation").Eval(context) == "2"


def test_event_path_planner():
    demos_path, task_path = example_files("seed000")
    task = load_task(task_path)
    demos = load_demonstrations(demos_path, task)
    system = EventPathPlanner.FromDemonstrations(task, demos, disposition("even"), "measured-time")
    context = system.CreateDefaultContext()
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("2"))
    system.ExecuteInitializationEvents(context)
    # Seed 000's all-equal path (exploration off).
    path = ("2", "5", "6", "7", "8", "54", "47", "1")
    assert system.GetOutputPort("event_path").Eval(context) == path
    assert system.GetOutputPort("next_state").Eval(context) == "5"
    # An unexpected event (21, not the planned 5): the planner replans from 21.
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("21"))
    context.SetTime(HDS_PERIOD_S)
    forced_unrestricted_update(system, context)
    assert system.GetOutputPort("event_path").Eval(context) == ("21", "27", "8", "54", "47", "1")
    np.testing.assert_array_equal(system.GetOutputPort("replans").Eval(context), [1.0])
    # The expected event: the plan advances, no replan.
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("27"))
    context.SetTime(2 * HDS_PERIOD_S)
    system.ExecuteForcedEvents(context)  # the same forced update, applied in one call
    assert system.GetOutputPort("event_path").Eval(context) == ("27", "8", "54", "47", "1")
    np.testing.assert_array_equal(system.GetOutputPort("replans").Eval(context), [1.0])


def test_contact_event_logger():
    system = ContactEventLogger()  # labels: the spindle task's
    context = system.CreateDefaultContext()
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("2"))
    system.GetInputPort("spindle_pose").FixValue(context, [0.1, 0.02, 0.3, 0.004])
    system.GetInputPort("left_force").FixValue(context, [1.0, -2.0])
    system.GetInputPort("right_force").FixValue(context, [0.0, 0.5])
    system.ExecuteInitializationEvents(context)
    assert system.GetOutputPort("events").Eval(context) == ()
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("21"))
    context.SetTime(0.25)
    forced_unrestricted_update(system, context)
    (row,) = system.GetOutputPort("events").Eval(context)
    assert (row.time, row.source, row.target, row.label) == (0.25, "2", "21", "a-6")
    np.testing.assert_allclose(
        [row.x, row.y, row.theta, row.delta, row.fl_x, row.fl_y, row.fr_x, row.fr_y],
        [0.1, 0.02, 0.3, 0.004, 1.0, -2.0, 0.0, 0.5],
    )


def test_contact_state_replay():
    system = ContactStateReplay([0.0, 1.0], ["2", "21"])  # stateless: a function of time
    context = system.CreateDefaultContext()
    assert system.GetOutputPort("formation").Eval(context) == "2"
    context.SetTime(1.0)
    assert system.GetOutputPort("formation").Eval(context) == "21"


def test_support_localiser(contact_sample):
    pose, forces, formation = contact_sample
    system = SupportLocaliser()
    context = system.CreateDefaultContext()
    system.GetInputPort("spindle_pose").FixValue(context, pose)
    system.GetInputPort("left_force").FixValue(context, forces[:2])
    system.GetInputPort("right_force").FixValue(context, forces[2:])
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make(formation))
    np.testing.assert_array_equal(system.GetOutputPort("corrected_pose").Eval(context), pose)
    before = system.estimate(context)
    forced_unrestricted_update(system, context)
    after = system.estimate(context)
    # One loaded contact sample: the filter used it and narrowed its uncertainty.
    assert context.get_discrete_state(0).get_value()[-1] == 1.0
    assert after.std.max() < before.std.max()
    offset = system.GetOutputPort("offset").Eval(context)
    np.testing.assert_allclose(offset[:2], after.offset)
    corrected = system.GetOutputPort("corrected_pose").Eval(context)
    np.testing.assert_allclose(corrected[:2], pose[:2] - after.offset)


def test_discrete_event_controller():
    catalogue = load_spindle_catalogue()
    system = DiscreteEventController({}, catalogue)  # no stored commands: geometric ones
    context = system.CreateDefaultContext()
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("2"))
    system.GetInputPort("event_path").FixValue(context, AbstractValue.Make(("2", "21", "1")))
    system.GetInputPort("spindle_pose").FixValue(context, np.array(DIMENSIONS.start_pose))
    assert system.GetOutputPort("command").Eval(context) == HOLD  # nothing sampled yet
    system.ExecuteInitializationEvents(context)
    assert system.GetOutputPort("event").Eval(context) == ("2", "21")
    command = system.GetOutputPort("command").Eval(context)
    assert isinstance(command, TaskCommand) and command != HOLD
    # The planned event happened: the next one is commanded at the next update.
    system.GetInputPort("formation").FixValue(context, AbstractValue.Make("21"))
    system.GetInputPort("event_path").FixValue(context, AbstractValue.Make(("21", "1")))
    context.SetTime(HDS_PERIOD_S)
    forced_unrestricted_update(system, context)
    assert system.GetOutputPort("event").Eval(context) == ("21", "1")
    np.testing.assert_array_equal(system.GetOutputPort("stalls").Eval(context), [0.0])


def test_hybrid_force_velocity_controller():
    system = HybridForceVelocityController()
    assert system.period == CONTROLLER_PERIOD_S
    context = system.CreateDefaultContext()
    q = solve_spindle_ik(*DIMENSIONS.start_pose[:3])
    system.GetInputPort("scorbot_state").FixValue(context, np.concatenate([q, np.zeros(5)]))
    system.GetInputPort("left_force").FixValue(context, np.zeros(2))
    system.GetInputPort("right_force").FixValue(context, np.zeros(2))
    system.GetInputPort("command").FixValue(context, AbstractValue.Make(TaskCommand.hold()))
    np.testing.assert_array_equal(system.GetOutputPort("joint_torques").Eval(context), 0.0)
    # A forced discrete update: the torques that hold the arm at rest against gravity.
    state = system.AllocateDiscreteVariables()
    system.CalcForcedDiscreteVariableUpdate(context, state)
    context.SetDiscreteState(state)
    tau = system.GetOutputPort("joint_torques").Eval(context)
    assert np.linalg.norm(tau) > 1.0 and np.all(np.abs(tau) <= system.effort_limits)
    np.testing.assert_allclose(system.GetOutputPort("task_velocity").Eval(context), 0.0)


def test_task_command_schedule():
    push = TaskCommand(selection=(0, 1, 1))
    system = TaskCommandSchedule([(0.0, TaskCommand.hold()), (1.0, push)])  # stateless
    context = system.CreateDefaultContext()
    assert system.GetOutputPort("command").Eval(context) == TaskCommand.hold()
    context.SetTime(1.5)
    assert system.GetOutputPort("command").Eval(context) == push


def test_periods_come_from_one_place():
    import inspect

    from hds_pbd.execution import Scenario, load_scenario

    for system in (ProcessMonitor, EventPathPlanner, ContactEventLogger, SupportLocaliser):
        default = inspect.signature(system.__init__).parameters["period_s"].default
        assert default == HDS_PERIOD_S, system.__name__
    dec = inspect.signature(DiscreteEventController.__init__).parameters["period_s"]
    assert dec.default == HDS_PERIOD_S
    hybrid = inspect.signature(HybridForceVelocityController.__init__).parameters["period"]
    assert hybrid.default == CONTROLLER_PERIOD_S
    for scenario in (Scenario(), load_scenario("default")):
        p = scenario.periods
        periods = (p.monitor_period_s, p.planner_period_s, p.dec_period_s)
        assert periods == (HDS_PERIOD_S,) * 3 and p.controller_period_s == HDS_PERIOD_S


@pytest.fixture(scope="module")
def free_spindle():
    """The free-spindle plant in a built diagram, and its default context."""
    builder = DiagramBuilder()
    plant, _ = MakeSpindlePlant(load_plant_scenario("free_spindle"), builder)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return plant, plant.GetMyContextFromRoot(context), diagram, context


def test_spindle_pose_sensor(free_spindle):
    plant, plant_context, _, _ = free_spindle
    std = np.array([0.001, 0.001, 0.01, 0.0001])
    system = SpindlePoseSensor(plant, std, seed=3)  # stateless: noise is a function of time
    context = system.CreateDefaultContext()
    poses = plant.get_body_poses_output_port().Eval(plant_context)
    system.GetInputPort("body_poses").FixValue(context, AbstractValue.Make(poses))
    system.GetInputPort("state").FixValue(
        context, plant.get_state_output_port().Eval(plant_context)
    )
    true = system.GetOutputPort("true_pose").Eval(context)
    np.testing.assert_allclose(true, [0.0, -0.08, 0.0, 0.0], atol=1e-12)  # the default pose
    first = system.GetOutputPort("spindle_pose").Eval(context).copy()
    assert 0 < np.linalg.norm((first - true) / std) < 10  # a few standard deviations
    context.SetTime(0.0005)  # the same sample-and-hold period: the same noise
    np.testing.assert_array_equal(system.GetOutputPort("spindle_pose").Eval(context), first)
    context.SetTime(0.0015)
    assert not np.array_equal(system.GetOutputPort("spindle_pose").Eval(context), first)


def test_support_force_sensor(free_spindle):
    plant, plant_context, _, _ = free_spindle
    system = SupportForceSensor(plant, force_std=0.0)  # stateless
    context = system.CreateDefaultContext()
    reactions = list(plant.get_reaction_forces_output_port().Eval(plant_context))
    left = int(plant.GetJointByName("left_support_weld").index())
    reactions[left] = SpatialForce(tau=np.zeros(3), f=np.array([1.0, 2.0, 0.0]))
    system.GetInputPort("reaction_forces").FixValue(context, AbstractValue.Make(reactions))
    fl = system.GetOutputPort("left_force").Eval(context)
    np.testing.assert_allclose(np.linalg.norm(fl), np.sqrt(5.0))
    np.testing.assert_array_equal(system.GetOutputPort("right_force").Eval(context), [0.0, 0.0])
    np.testing.assert_allclose(system.GetOutputPort("forces").Eval(context), [*fl, 0.0, 0.0])


def test_teleop_command_source():
    from hds_pbd.teleop import ScriptedInput, TeleopCommand, TeleopCommandSource

    device = ScriptedInput([(0.0, TeleopCommand(velocity=(0.01, 0.0, 0.0)))])
    system = TeleopCommandSource(device, [0.0, -0.08, 0.0])
    context = system.CreateDefaultContext()
    system.GetInputPort("spindle_pose").FixValue(context, [0.0, -0.08, 0.0, 0.0])
    system.ExecuteInitializationEvents(context)  # the device's baseline, a poll at t = 0
    desired = system.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired[:3], [0.0, -0.08, 0.0], atol=1e-12)
    np.testing.assert_allclose(desired[3:], [0.01, 0.0, 0.0], atol=1e-12)  # moving at 10 mm/s
    assert context.get_discrete_state(0).value()[0] == 0.0  # polled at t = 0
    context.SetTime(0.1)
    forced_unrestricted_update(system, context)  # one poll, now
    held = context.get_discrete_state(0).value()
    assert held[0] == pytest.approx(0.1)  # the poll time
    np.testing.assert_allclose(held[1:3], [0.001, -0.08], atol=1e-9)  # the set-point then
    desired = system.GetOutputPort("desired_state").Eval(context)
    np.testing.assert_allclose(desired[:2], [0.001, -0.08], atol=1e-9)
    np.testing.assert_array_equal(system.GetOutputPort("finished").Eval(context), [0.0])


def test_timed_update_adds_the_wall_time_even_when_the_update_raises():
    from hds_pbd.systems.timing import timed_update

    class Block:
        compute_time_s = 0.0

        @timed_update
        def update(self, fail: bool) -> str:
            if fail:
                raise RuntimeError("update failed")
            return "done"

    block = Block()
    assert block.update(False) == "done"
    first = block.compute_time_s
    assert first > 0.0
    with pytest.raises(RuntimeError, match="update failed"):
        block.update(True)
    assert block.compute_time_s > first
    assert Block.update.__name__ == "update"
