"""The Event Path Planner's policy: a pure step over a frozen state, without Drake."""

import dataclasses as dc
import math
import subprocess
import sys

import networkx as nx
import pytest

from hds_pbd.planner import Planner
from hds_pbd.planner_policy import NO_PLAN, PlannerParams, PlannerPolicy, PlannerState


def _planner(edges):
    graph = nx.DiGraph()
    for a, b, cost in edges:
        graph.add_edge(a, b, cost=cost)
    return Planner(graph, "G")


# A -> C -> G costs 2, A -> B -> G 3; B -> A and C -> A lead back.
TWO_WAYS = [("A", "C", 1.0), ("C", "G", 1.0), ("A", "B", 1.0), ("B", "G", 2.0)]
TWO_WAYS += [("B", "A", 1.0), ("C", "A", 1.0)]

# A -> B -> C -> G, each event costing 1; B <-> D a loop that gets nowhere.
LOOP = [("A", "B", 1.0), ("B", "C", 1.0), ("C", "G", 1.0), ("B", "D", 1.0), ("D", "B", 1.0)]


def _policy(edges=TWO_WAYS, **params):
    return PlannerPolicy(_planner(edges), PlannerParams(**params))


def _run(policy, samples, start="A"):
    """The steps after each ``(t, formation)`` or ``(t, formation, stalls)`` sample."""
    held = policy.initial_state(0.0, start)
    out = []
    for t, formation, *stalls in samples:
        done = policy.step(held, t, formation, *stalls)
        held = done.state
        out.append(done)
    return out


def test_the_policy_imports_no_drake():
    code = "import sys, hds_pbd.planner_policy; print('pydrake' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("failure_factor", 0.5, "failure_factor must be >= 1, got 0.5"),
        ("confirm_s", -1.0, "confirm_s must be >= 0, got -1.0"),
        ("restart_after_s", 0.0, "restart_after_s must be > 0, got 0.0"),
        ("max_restarts", -1, "max_restarts must be an int >= 0, got -1"),
        ("max_restarts", 1.5, "max_restarts must be an int >= 0, got 1.5"),
    ],
)
def test_parameters_are_checked_once_naming_the_parameter_and_value(name, value, message):
    with pytest.raises(ValueError) as e:
        PlannerParams(**{name: value})
    assert str(e.value) == message


def test_parameters_are_frozen_floats():
    params = PlannerParams(failure_factor=4, restart_after_s=2)
    assert type(params.failure_factor) is float and params.restart_after_s == 2.0
    assert params.restarts and not PlannerParams().restarts
    with pytest.raises(dc.FrozenInstanceError):
        params.confirm_s = 1.0


def test_the_first_plan_keeping_it_and_advancing_along_it():
    policy = _policy()
    first = policy.initial_state(0.5, "A", stalls=2)
    assert first.plan.path == ("A", "C", "G") and first.plan.cost == 2.0
    assert (first.home, first.stalls, first.best, first.best_at) == ("A", 2, math.inf, 0.5)
    # The same state: nothing to do.
    kept = policy.step(first, 0.6, "A")
    assert not kept.changed and kept.state is first
    # The plan's next state: the plan advances, its first event's cost off; no replan.
    advanced = policy.step(first, 0.7, "C")
    assert advanced.changed and not advanced.replanned
    assert advanced.state.plan.path == ("C", "G") and advanced.state.plan.cost == 1.0
    assert advanced.state.current == "C"
    assert policy.step(first, 0.7, "nowhere").state.plan is NO_PLAN


def test_an_unexpected_event_replans_and_counts_a_failure_at_once_without_confirm():
    # B instead of C: a replan from B; with a failure factor, A -> C failed once.
    (done,) = _run(_policy(), [(0.1, "B")])
    assert done.replanned and done.state.plan.path == ("B", "G") and done.state.failures == ()
    (done,) = _run(_policy(failure_factor=10.0), [(0.1, "B")])
    assert done.replanned and dict(done.state.failures) == {("A", "C"): 1}
    # Back at A: that pre-empts B -> G, which fails too (x 10); A -> C -> G costs 10 + 1.
    back = _run(_policy(failure_factor=10.0), [(0.1, "B"), (0.2, "A")])[-1].state
    assert dict(back.failures) == {("A", "C"): 1, ("B", "G"): 1}
    assert back.plan.path == ("A", "C", "G") and back.plan.cost == pytest.approx(11.0)


def test_a_rising_stall_count_fails_the_planned_event_and_replans():
    policy = _policy(failure_factor=10.0, confirm_s=1.0)  # a stall needs no confirming
    first, second, third = _run(policy, [(0.1, "A", 0), (0.2, "A", 1), (0.3, "A", 1)])
    assert not first.changed
    assert second.replanned and dict(second.state.failures) == {("A", "C"): 1}
    assert second.state.stalls == 1 and second.state.plan.path == ("A", "B", "G")
    assert not third.changed  # the count did not rise again


def test_a_flicker_is_forgiven_until_the_flickers_add_up_to_confirm_s():
    policy = _policy(failure_factor=10.0, confirm_s=0.05)
    # B for 0.03 s, pre-empting A -> C: pending, then a flicker of 0.03 s, no failure.
    b, a = _run(policy, [(0.1, "B"), (0.13, "A")])
    assert b.replanned and b.state.pending == (("A", "C"), 0.1) and b.state.failures == ()
    assert a.state.failures == ()
    assert a.state.pending == (("B", "G"), 0.13)  # A pre-empts B -> G in its turn
    [(event, seconds)] = a.state.flickers
    assert event == ("A", "C") and seconds == pytest.approx(0.03)
    assert a.state.plan.path == ("A", "C", "G")  # no penalty: the same way again
    # B again at 0.2 s: A lasted 0.07 s, so B -> G counts. Back at A at 0.23 s: another
    # 0.03 s of A -> C pre-empted, 0.06 s >= 0.05 s in all: it counts once, flickers cleared.
    steps = _run(policy, [(0.1, "B"), (0.13, "A"), (0.2, "B"), (0.23, "A")])
    assert dict(steps[2].state.failures) == {("B", "G"): 1}
    last = steps[-1].state
    assert last.failures == ((("B", "G"), 1), (("A", "C"), 1)) and last.flickers == ()
    assert last.plan.cost == pytest.approx(11.0)  # A -> C at 10 x, B -> G at 10 x


def test_a_pre_emption_that_lasts_confirm_s_is_counted():
    policy = _policy(failure_factor=10.0, confirm_s=0.05)
    b, early, lasted = _run(policy, [(0.1, "B"), (0.14, "B"), (0.15, "B")])
    assert not early.changed  # 0.04 s: still pending
    assert lasted.changed and not lasted.replanned
    assert dict(lasted.state.failures) == {("A", "C"): 1} and lasted.state.pending == ()


def test_a_dead_end_plans_back_the_way_the_robot_came():
    dead_end = [("A", "B", 1.0), ("B", "G", 1.0), ("A", "D", 5.0), ("D", "E", 1.0)]
    (done,) = _run(_policy(dead_end), [(0.1, "D")])
    assert done.state.plan.path == ("D", "A", "B", "G") and done.state.plan.cost == 2.0
    assert not done.state.plan.events[0].demonstrated
    (done,) = _run(_policy(dead_end, retreat=False), [(0.1, "D")])
    assert done.state.plan is NO_PLAN and done.replanned


def test_a_restart_after_the_limit_without_progress_then_on_from_home():
    policy = _policy(LOOP, restart_after_s=0.5, max_restarts=1)
    # B (cost to go 2) at 0.1 s is the best; round B <-> D gets no nearer.
    samples = [(0.1, "B"), (0.2, "D"), (0.3, "B"), (0.59, "D"), (0.6, "D")]
    steps = _run(policy, samples)
    assert steps[0].state.best == 2.0 and steps[0].state.best_at == 0.1
    assert steps[3].state.restarts == 0
    restart = steps[4]
    assert restart.replanned and restart.state.homing and restart.state.restarts == 1
    assert restart.state.plan.path == ("D", "A", "B", "C", "G")  # home in one event
    assert restart.state.failures == () and restart.state.best_at == 0.6
    # On the way back, a new state is neither failure nor progress: still homeward.
    held = restart.state
    back = policy.step(held, 0.7, "B")
    assert back.replanned and back.state.plan.path == ("B", "A", "B", "C", "G")
    assert policy.step(back.state, 0.8, "B").changed is False
    # Home: on from there, progress measured afresh, no replan counted.
    home = policy.step(back.state, 0.9, "A")
    assert home.changed and not home.replanned and not home.state.homing
    assert home.state.plan.path == ("A", "B", "C", "G") and home.state.best_at == 0.9
    # At most max_restarts: the loop again, and no second restart.
    state = home.state
    for t, formation in [(1.0, "B"), (1.1, "D"), (1.6, "D"), (2.0, "B")]:
        state = policy.step(state, t, formation).state
    assert state.restarts == 1 and not state.homing


def test_a_state_is_a_frozen_value():
    with pytest.raises(dc.FrozenInstanceError):
        PlannerState().current = "A"
