"""EventPathPlanner: ports, initial plan, advancing, replanning, in a small Diagram."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from hds_pbd.costs import Weights
from hds_pbd.demos import parse_demonstrations
from hds_pbd.planner import Plan
from hds_pbd.systems import NO_PLAN, EventPathPlanner, PlannerState
from hds_pbd.task import load_task
from tests.helpers import DEMOS_CSV, write_example


class ScriptedStates(LeafSystem):
    """Outputs ``states[k]`` for ``times[k] <= t < times[k+1]``: a stand-in monitor."""

    def __init__(self, times, states):
        super().__init__()
        self._times = np.asarray(times, dtype=float)
        self._states = list(states)
        self.DeclareAbstractOutputPort("contact_state", lambda: AbstractValue.Make(""), self._calc)

    def _calc(self, context, output):
        k = int(np.searchsorted(self._times, context.get_time(), side="right")) - 1
        output.set_value(self._states[max(k, 0)])


class _ToVector(LeafSystem):
    """A scripted abstract number as a vector of size 1."""

    def __init__(self):
        super().__init__()
        self.DeclareAbstractInputPort("count", AbstractValue.Make(""))
        self.DeclareVectorOutputPort(
            "count", 1, lambda c, out: out.SetFromVector([float(self.get_input_port().Eval(c))])
        )


@pytest.fixture
def planner_system(tmp_path):
    demos_path, task_path = write_example(tmp_path)
    task = load_task(task_path)
    demos = parse_demonstrations(DEMOS_CSV, demos_path, task)
    # Even weights, exploration off: A-C-G (hand-computed in test_costs.py).
    return EventPathPlanner.FromDemonstrations(
        task, demos, Weights(1, 1, 1, 1, 1000), "path-length", period_s=0.01
    )


def _diagram(system, times, states, stalls=None):
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("monitor", ScriptedStates(times, states))
    planner = builder.AddNamedSystem("planner", system)
    builder.Connect(source.get_output_port(), planner.GetInputPort("contact_state"))
    if stalls is not None:  # (times, counts): a stand-in controller's stall count
        counts = builder.AddNamedSystem("stalls", ScriptedStates(*stalls))
        to_vector = builder.AddSystem(_ToVector())
        builder.Connect(counts.get_output_port(), to_vector.get_input_port())
        builder.Connect(to_vector.get_output_port(), planner.GetInputPort("stalls"))
    builder.ExportOutput(planner.GetOutputPort("event_path"), "planner.event_path")
    builder.ExportOutput(planner.GetOutputPort("replans"), "planner.replans")
    builder.ExportOutput(planner.GetOutputPort("next_state"), "planner.next_state")
    builder.ExportOutput(planner.GetOutputPort("plan"), "planner.plan")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    return diagram, simulator


def _read(diagram, simulator):
    context = simulator.get_context()
    return (
        diagram.GetOutputPort("planner.event_path").Eval(context),
        int(diagram.GetOutputPort("planner.replans").Eval(context)[0]),
        diagram.GetOutputPort("planner.next_state").Eval(context),
    )


def test_ports(planner_system):
    s = planner_system
    assert [s.get_input_port(i).get_name() for i in range(s.num_input_ports())] == [
        "contact_state",
        "stalls",
    ]
    assert s.GetInputPort("stalls").size() == 1
    names = [s.get_output_port(i).get_name() for i in range(s.num_output_ports())]
    assert names == ["event_path", "plan", "next_state", "replans"]
    assert s.GetOutputPort("replans").size() == 1
    context = s.CreateDefaultContext()
    assert context.num_abstract_states() == 1 and context.num_discrete_state_groups() == 1
    assert context.get_abstract_state(0).get_value() == PlannerState("", NO_PLAN)


def test_plans_at_initialization(planner_system):
    diagram, simulator = _diagram(planner_system, [0.0], ["A"])
    assert _read(diagram, simulator) == (("A", "C", "G"), 0, "C")
    plan = diagram.GetOutputPort("planner.plan").Eval(simulator.get_context())
    assert isinstance(plan, Plan) and plan.cost == pytest.approx(43.4)


def test_expected_events_advance_without_replanning(planner_system):
    diagram, simulator = _diagram(planner_system, [0.0, 0.1, 0.2], ["A", "C", "G"])
    simulator.AdvanceTo(0.15)
    assert _read(diagram, simulator) == (("C", "G"), 0, "G")
    plan = diagram.GetOutputPort("planner.plan").Eval(simulator.get_context())
    assert plan.cost == pytest.approx(9.2) and len(plan.events) == 1
    simulator.AdvanceTo(0.25)
    assert _read(diagram, simulator) == (("G",), 0, "")


def test_unexpected_event_replans_from_the_new_state(planner_system):
    diagram, simulator = _diagram(planner_system, [0.0, 0.1], ["A", "B"])
    simulator.AdvanceTo(0.05)
    assert _read(diagram, simulator)[:2] == (("A", "C", "G"), 0)
    simulator.AdvanceTo(0.15)
    assert _read(diagram, simulator) == (("B", "G"), 1, "G")
    simulator.AdvanceTo(0.3)  # staying in B is no new event
    assert _read(diagram, simulator)[1] == 1


def test_unknown_state_holds_no_plan_then_recovers(planner_system):
    diagram, simulator = _diagram(planner_system, [0.0, 0.1, 0.2], ["A", "lost", "C"])
    simulator.AdvanceTo(0.15)
    assert _read(diagram, simulator) == ((), 1, "")
    simulator.AdvanceTo(0.25)
    assert _read(diagram, simulator) == (("C", "G"), 2, "G")


def test_state_lives_in_the_context(planner_system):
    diagram, simulator = _diagram(planner_system, [0.0, 0.1], ["A", "B"])
    before = simulator.get_context().Clone()
    simulator.AdvanceTo(0.15)
    planner = diagram.GetSubsystemByName("planner")
    after = planner.GetMyContextFromRoot(simulator.get_context())
    earlier = planner.GetMyContextFromRoot(before)
    assert planner.GetOutputPort("event_path").Eval(after) == ("B", "G")
    assert planner.GetOutputPort("event_path").Eval(earlier) == ("A", "C", "G")


def test_period_must_be_positive(planner_system):
    with pytest.raises(ValueError, match="period_s must be > 0"):
        EventPathPlanner(planner_system.planner, period_s=0.0)


def test_events_that_keep_failing_get_costlier(planner_system):
    # A -> C planned, B happens instead, then back to A: without a failure factor the
    # same plan again; with one, A -> C now costs 100 x and the plan goes another way.
    times, states = [0.0, 0.1, 0.2], ["A", "B", "A"]
    diagram, simulator = _diagram(planner_system, times, states)
    simulator.AdvanceTo(0.25)
    assert _read(diagram, simulator)[:2] == (("A", "C", "G"), 2)
    learning = EventPathPlanner(planner_system.planner, period_s=0.01, failure_factor=100.0)
    diagram, simulator = _diagram(learning, times, states)
    simulator.AdvanceTo(0.25)
    path, replans, _ = _read(diagram, simulator)
    assert replans == 2 and path[0] == "A" and path[1] != "C"
    held = learning.GetMyContextFromRoot(simulator.get_context()).get_abstract_state(0)
    assert dict(held.get_value().failures) == {("A", "C"): 1, ("B", "G"): 1}
    with pytest.raises(ValueError, match="failure_factor"):
        EventPathPlanner(planner_system.planner, failure_factor=0.5)


def test_a_flicker_costs_no_penalty_when_failures_wait_to_be_confirmed(planner_system):
    planner = planner_system.planner

    def failures_after(times, states, until):
        system = EventPathPlanner(planner, period_s=0.01, failure_factor=100.0, confirm_s=0.05)
        diagram, simulator = _diagram(system, times, states)
        simulator.AdvanceTo(until)
        held = system.GetMyContextFromRoot(simulator.get_context()).get_abstract_state(0)
        return _read(diagram, simulator), held.get_value()

    # A -> C planned; B for 0.03 s (< 0.05 s) and back to A: replanned twice, and A -> C is
    # not counted as failed (B -> G is: A, which pre-empted it, has lasted).
    (path, replans, _), value = failures_after([0.0, 0.1, 0.13], ["A", "B", "A"], 0.3)
    assert replans == 2 and path == ("A", "C", "G") and dict(value.failures) == {("B", "G"): 1}
    # B held 0.1 s: A -> C counts once B has lasted 0.05 s, and the plan from A then avoids it.
    (path, replans, _), value = failures_after([0.0, 0.1, 0.2], ["A", "B", "A"], 0.3)
    assert dict(value.failures)[("A", "C")] == 1 and path[:2] != ("A", "C")
    # While B has not lasted long enough yet, the failure is pending.
    _, value = failures_after([0.0, 0.1], ["A", "B"], 0.12)
    assert value.failures == () and value.pending[0] == ("A", "C")
    # A flicker is remembered: 0.03 s of B pre-empting A -> C.
    _, value = failures_after([0.0, 0.1, 0.13], ["A", "B", "A"], 0.3)
    [(event, seconds)] = value.flickers
    assert event == ("A", "C") and seconds == pytest.approx(0.03)
    # Two flickers of 0.03 s add up to more than 0.05 s: A -> C counts as failed once.
    (path, _, _), value = failures_after(
        [0.0, 0.1, 0.13, 0.2, 0.23], ["A", "B", "A", "B", "A"], 0.3
    )
    assert dict(value.failures)[("A", "C")] == 1 and path[:2] != ("A", "C")
    assert ("A", "C") not in dict(value.flickers)
    with pytest.raises(ValueError, match="confirm_s"):
        EventPathPlanner(planner, confirm_s=-1.0)


def test_stalls_count_as_failures_of_the_planned_event(planner_system):
    # The monitor stays in A; the controller reports a stall at 0.1 s and at 0.2 s.
    stalls = ([0.0, 0.1, 0.2], ["0", "1", "2"])
    plain = EventPathPlanner(planner_system.planner, period_s=0.01)
    diagram, simulator = _diagram(plain, [0.0], ["A"], stalls)
    simulator.AdvanceTo(0.25)
    assert _read(diagram, simulator) == (("A", "C", "G"), 2, "C")  # replanned, same way
    learning = EventPathPlanner(planner_system.planner, period_s=0.01, failure_factor=100.0)
    diagram, simulator = _diagram(learning, [0.0], ["A"], stalls)
    simulator.AdvanceTo(0.15)
    path, replans, _ = _read(diagram, simulator)
    assert replans == 1 and path[:2] != ("A", "C")  # A -> C failed once: 100 x dearer
    simulator.AdvanceTo(0.25)
    held = learning.GetMyContextFromRoot(simulator.get_context()).get_abstract_state(0)
    value = held.get_value()
    assert value.stalls == 2 and value.current == "A"
    assert dict(value.failures)[("A", "C")] == 1 and len(dict(value.failures)) == 2
    # A count that does not rise is no stall: nothing happens.
    fresh = EventPathPlanner(planner_system.planner, period_s=0.01, failure_factor=100.0)
    diagram, simulator = _diagram(fresh, [0.0], ["A"], ([0.0], ["3"]))
    simulator.AdvanceTo(0.2)
    assert _read(diagram, simulator) == (("A", "C", "G"), 0, "C")


def test_planner_with_factors(planner_system):
    base = planner_system.planner
    assert base.plan("A").path == ("A", "C", "G")
    assert base.with_factors({("A", "C"): 100.0}).plan("A").path != ("A", "C", "G")
    assert base.with_factors({("X", "Y"): 3.0}).plan("A").path == ("A", "C", "G")
    with pytest.raises(ValueError, match=">= 0"):
        base.with_factors({("A", "C"): -1.0})


def test_a_dead_end_of_the_task_graph_plans_back_the_way_the_robot_came():
    import networkx as nx

    from hds_pbd.planner import Planner

    # A -> B -> G; A -> D -> E, and neither D nor E leads on to G.
    graph = nx.DiGraph()
    for a, b, c in [("A", "B", 1.0), ("B", "G", 1.0), ("A", "D", 5.0), ("D", "E", 1.0)]:
        graph.add_edge(a, b, cost=c)
    planner = Planner(graph, "G")
    times, states = [0.0, 0.1], ["A", "D"]
    system = EventPathPlanner(planner, period_s=0.01)
    diagram, simulator = _diagram(system, times, states)
    simulator.AdvanceTo(0.15)
    path, replans, next_state = _read(diagram, simulator)
    assert path == ("D", "A", "B", "G") and next_state == "A" and replans == 1
    plan = diagram.GetOutputPort("planner.plan").Eval(simulator.get_context())
    assert plan.events[0].source == "D" and not plan.events[0].demonstrated
    assert plan.cost == pytest.approx(2.0)
    # Without retreats, or from a state the graph does not hold, there is no plan.
    diagram, simulator = _diagram(EventPathPlanner(planner, retreat=False), times, states)
    simulator.AdvanceTo(0.15)
    assert _read(diagram, simulator)[0] == ()
    diagram, simulator = _diagram(EventPathPlanner(planner), times, ["A", "lost"])
    simulator.AdvanceTo(0.15)
    assert _read(diagram, simulator)[0] == ()
