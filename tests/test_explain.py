"""Naming a path's strategies and the cost terms that decided it, against hand-computed cases."""

import pytest

from hds_pbd.costs import Weights
from hds_pbd.demos import parse_demonstrations
from hds_pbd.explain import deciding_terms, strategies_of
from hds_pbd.task import load_task
from tests.helpers import DEMOS_CSV, write_example

DEMONSTRATED = {
    "d1": (["2", "33", "62", "20", "61", "1"], "head=direct-head,body=push-forward"),
    "d2": (["2", "12", "153", "74", "62", "20", "61", "1"], "head=guided,body=creep-over"),
    "d3": (["2", "4", "92", "6", "42", "1"], "head=delayed,body=direct-body"),
}


def test_strategies_from_the_longest_shared_beginning_and_end():
    # d1's own path: d1 shares all of it.
    assert strategies_of(["2", "33", "62", "20", "61", "1"], DEMONSTRATED) == (
        "direct-head",
        "push-forward",
    )
    # A path that ends as both d1 and d2 do (62-20-61-1) names both body strategies.
    assert strategies_of(["2", "5", "62", "20", "61", "1"], DEMONSTRATED) == (
        "?",
        "push-forward or creep-over",
    )
    assert strategies_of(["2", "12", "153", "74", "62", "20", "1"], DEMONSTRATED) == (
        "guided",
        "?",  # only the goal in common at the end
    )
    assert strategies_of(["2", "4", "92", "6", "42", "1"], DEMONSTRATED) == (
        "delayed",
        "direct-body",
    )


@pytest.fixture
def example(tmp_path):
    demos_path, task_path = write_example(tmp_path)
    task = load_task(task_path)
    return task, parse_demonstrations(DEMOS_CSV, source=demos_path, task=task)


def test_time_takes_the_shorter_path_by_its_length(example):
    task, demos = example
    # Lengths in mm: A-B-G 200 + 100, A-C-G 200 + 200; Cn 1 + 1 against 2 + 2;
    # Cr 1.03 + 1.01 against 1.03 + 1.005.
    path, comparisons = deciding_terms(task, demos, "path-length", "time", {"x": "A-C-G"})
    assert path == "A-B-G"
    (c,) = comparisons  # Ct alone also selects A-B-G: only the other path is compared
    assert c.other == "A-C-G" and c.why == "x's path"
    assert c.advantage == pytest.approx({"Ct": 10 * 100, "Cr": -0.005, "Ce": 0.0, "Cn": 2.0})
    assert c.decisive == "Ct"
    assert c.as_text().startswith("over A-C-G (x's path): Ct +1e+03 decided (Cr -0.005")


def test_reliability_is_outweighed_by_the_length(example):
    task, demos = example
    path, comparisons = deciding_terms(task, demos, "path-length", "reliability")
    assert path == "A-B-G"
    (c,) = comparisons
    assert c.other == "A-C-G" and c.why == "best by Cr alone"
    # W_r = 10 on Cr (A-C-G better by 0.005), W_t = 1 on 100 mm more, W_n = 1 on Cn 2 more.
    assert c.advantage == pytest.approx({"Ct": 100.0, "Cr": -0.05, "Ce": 0.0, "Cn": 2.0})
    assert c.decisive == "Ct"


def test_weights_given_and_no_alternative(example):
    task, demos = example
    path, comparisons = deciding_terms(
        task, demos, "path-length", "even", {"time": "A-B-G"}, weights=Weights(1, 1, 1, 1)
    )
    assert path == "A-B-G" and comparisons == []


def test_a_sketchs_strategy_is_its_own_head_and_body():
    # Another task's recordings name their strategy whole (the sketch's name).
    shown = {
        "straight-in-1": (("2", "1"), "straight-in"),
        "tilt-1": (("2", "43", "16", "2", "1"), "tilt-and-rotate"),
    }
    assert strategies_of(["2", "43", "16", "1"], shown) == ("tilt-and-rotate", "?")
    assert strategies_of(["2", "1"], shown) == ("straight-in", "straight-in or tilt-and-rotate")


def test_the_margin_is_the_whole_cost_difference(example):
    task, demos = example
    path, (c,) = deciding_terms(task, demos, "path-length", "time", {"x": "A-C-G"})
    # The weighted terms add up to the cost difference (every event demonstrated).
    assert c.margin == pytest.approx(sum(c.advantage.values()))
    assert c.margin == pytest.approx(10 * 100 - 0.005 + 2.0)
    # A-B-G: W_t = 10 on 300 mm, Cr 1.03 + 1.01, Ce 1 + 1, Cn 1 + 1.
    assert c.cost == pytest.approx(10 * 300 + 2.04 + 2 + 2)
    # 1002 of 3006: 33 %.
    assert c.as_text().endswith(", won by 1e+03 (33 %)")
