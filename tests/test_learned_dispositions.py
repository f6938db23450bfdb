"""What the default demonstrations teach: the dispositions' paths on the learned file."""

import networkx as nx
import pytest

from hds_pbd.contact.formations import spindle_task_path
from hds_pbd.costs import DISPOSITIONS, CostModel, cost_graph, event_costs, task_graph
from hds_pbd.demonstrator import default_demonstrations_dir
from hds_pbd.demos import load_demonstrations
from hds_pbd.interpreter import learn
from hds_pbd.planner import Planner
from hds_pbd.task import load_task


@pytest.fixture(
    scope="module",
    params=[("learned", "path-length")],
    ids=["learned-monitor"],
)
def learned(request, tmp_path_factory):
    """The default set read by the learned monitor (whose paths agree with the truth's),
    planned with the default cost model, lengths in millimetres (in metres Cr swamps every
    other term and all three checks fail on those paths)."""
    monitor, model = request.param
    out = tmp_path_factory.mktemp("learned") / "demos.csv"
    recordings = sorted(str(p) for p in default_demonstrations_dir().glob("demo*.csv"))
    assert len(recordings) == 6
    learn(recordings, str(out), monitor=monitor)
    task = load_task(spindle_task_path())
    demos = load_demonstrations(str(out), task)
    graph = task_graph(task, demos)
    plans = {}
    for name in ("time", "reliability", "effort"):
        db = event_costs(graph, task, DISPOSITIONS[name].with_u(1000), model, demos)
        planner = Planner(cost_graph(db, graph), task.goal, CostModel.parse(model).terms)
        plans[name] = planner.plan(task.start)
    return task, graph, plans


def test_effort_takes_the_fewest_events_of_graph_a(learned):
    task, graph, plans = learned
    graph_a = nx.DiGraph([(a, b) for a, b, d in graph.edges(data=True) if d["demonstrated"]])
    fewest = nx.shortest_path_length(graph_a, task.start, task.goal)
    assert len(plans["effort"].events) == fewest
    assert all(e.demonstrated for e in plans["effort"].events)


def test_reliability_goes_through_formations_at_least_as_constrained_as_time(learned):
    # Seed 001's reliability path is the more constrained one. On the bundled six the
    # guided path and the direct one are a near tie for reliability (0.13 % read by the
    # weights shipped before 2026-12-22, which gave it the guided path; 5.4 % the other
    # way read by the truth at the sensors' resolution; docs/results/defaults.md): the
    # property that holds is that stressing W_r never selects a less constrained path.
    task, _, plans = learned

    def mean_dof(plan):
        return sum(task.dof(s) for s in plan.path[:-1]) / len(plan.events)

    assert mean_dof(plans["reliability"]) <= mean_dof(plans["time"])


def test_time_takes_the_shortest_cspace_length(learned):
    _, _, plans = learned
    length = {name: sum(e.terms["Ct"] for e in plan.events) for name, plan in plans.items()}
    assert length["time"] == min(length.values())
