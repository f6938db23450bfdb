"""Sketches of strategies as waypoint files: format, errors, the shipped sketches."""

import math
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.demonstration.plans import (
    BODY_STRATEGIES,
    HEAD_STRATEGIES,
    Guarded,
    Hold,
    Move,
    Strategy,
)
from hds_pbd.demonstration.waypoints import (
    Sketch,
    bundled_sketch_path,
    check_fixtures,
    format_waypoints,
    load_waypoints,
    parse_waypoints,
    plan_demonstration,
    sketch_name,
)
from hds_pbd.errors import InputError

ROOT = Path(__file__).resolve().parents[1]

GOOD = """\
version: 1
task: spindle
strategy: mine
segments:
  - hold: {duration: 0.3}
  - move: {to: [0.06, -0.015, -0.173], duration: 1.4, wiggle: true}
  - push: {velocity: [0.0034, 0.0197, 0.0], fixture: right, force: 0.5, retry: true}
  - move: {by: [0.00026, 0.0015, 0.0], duration: 0.3}
  - push: {velocity: [-0.02, 0.0, 0.0], compression: 0.018, timeout: 2.5}
  - move: {to: [-0.0377, 0.033, 0.07], duration: 1.3, pivot: [-0.135, 0.0262]}
"""


def test_a_sketch_reads_into_the_hands_segments():
    s = parse_waypoints(GOOD, "w.yaml")
    assert (s.task, s.strategy, s.source) == ("spindle", "mine", "w.yaml")
    assert s.segments == (
        Hold(0.3),
        Move((0.06, -0.015, -0.173), 1.4, wiggle=True),
        Guarded((0.0034, 0.0197, 0.0), side="right", force=0.5, timeout=2.0, retry=True),
        Move((0.00026, 0.0015, 0.0), 0.3, relative=True),
        Guarded((-0.02, 0.0, 0.0), side="any", delta=0.018, timeout=2.5),
        Move((-0.0377, 0.033, 0.07), 1.3, pivot=(-0.135, 0.0262)),
    )


def test_format_reads_back_to_the_same_segments_bit_for_bit():
    s = parse_waypoints(GOOD)
    # Values with no short decimal form survive too (repr round-trips).
    odd = Move((math.pi / 7, -1e-17, 0.1 + 0.2), 1 / 3, pivot=(math.e, 2.0**-30))
    sketch = Sketch("spindle", "mine", (*s.segments, odd), description="a: b")
    back = parse_waypoints(format_waypoints(sketch, "two\nlines"))
    assert back.segments == sketch.segments
    assert back.description == "a: b"


@pytest.mark.parametrize(
    "change, line, needle",
    [
        (("wiggle: true", "wiggel: true"), 6, "unknown key"),
        (("{duration: 0.3}", "{duration: -1}"), 5, "must be >= 0"),
        (("to: [0.06, -0.015, -0.173]", "to: [0.06, -0.015]"), 6, "list of 3 numbers"),
        (("{by: [0.00026", "{to: [0, 0, 0], by: [0.00026"), 8, "not both"),
        (("force: 0.5,", ""), 7, "a force or a compression"),
        (("fixture: right", "fixture: right side"), 7, "letters, digits"),
        (("- hold:", "- wait:"), 5, "unknown segment"),
        (("version: 1", "version: 2"), 1, "format version"),
    ],
)
def test_errors_name_the_file_line_and_key(change, line, needle):
    text = GOOD.replace(*change)
    with pytest.raises(InputError, match=needle) as err:
        parse_waypoints(text, "w.yaml")
    assert f"w.yaml:{line}" in str(err.value)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(InputError, match="nope.yaml"):
        load_waypoints(tmp_path / "nope.yaml")


def test_check_fixtures_names_the_push_whose_fixture_has_no_load_cell():
    s = parse_waypoints(GOOD.replace("fixture: right", "fixture: block"), "w.yaml")
    check_fixtures(parse_waypoints(GOOD), ("left", "right"))  # passes
    with pytest.raises(InputError, match=r"segments\[2\]\.push\.fixture.*no load cell"):
        check_fixtures(s, ("left", "right"))


def _strategies():
    return [
        Strategy(h, b)
        for h in HEAD_STRATEGIES
        for b in BODY_STRATEGIES
        if h != "delayed" or b == "direct-body"
    ]


@pytest.mark.parametrize("strategy", _strategies(), ids=lambda s: s.text())
def test_every_spindle_strategy_is_a_shipped_sketch(strategy):
    path = bundled_sketch_path("spindle", sketch_name(strategy))
    assert path.parent == ROOT / "models" / "spindle" / "demonstrations"
    sketch = load_waypoints(path)
    assert (sketch.task, sketch.strategy) == ("spindle", strategy.text())
    assert plan_demonstration(strategy) == list(sketch.segments)
    check_fixtures(sketch, ("left", "right"))
    # Every plan starts with a pause and ends held still at the goal pose.
    assert isinstance(sketch.segments[0], Hold) and isinstance(sketch.segments[-1], Hold)
    last = [s for s in sketch.segments if isinstance(s, Move) and not s.relative][-1]
    np.testing.assert_allclose(last.target, (-0.0025, 0.027, 0.0), atol=1e-12)


def test_an_unshipped_sketch_is_refused_naming_the_shipped_ones():
    with pytest.raises(InputError, match="shipped: delayed"):
        bundled_sketch_path("spindle", "sideways")


def test_the_peg_sketches_rest_on_its_block_and_end_at_its_goal():
    from hds_pbd.contact.geometry import TaskGeometry
    from hds_pbd.task_model import load_task_model

    task = load_task_model(ROOT / "models" / "peg_in_hole" / "task_model.yaml")
    g = TaskGeometry(task)
    cells = tuple(f.name for f in task.fixtures if f.load_cell)
    names = sorted(p.stem for p in (ROOT / "models" / "peg_in_hole" / "demonstrations").glob("*"))
    assert names == ["slide-along-face", "straight-in", "tilt-and-rotate"]
    for name in names:
        sketch = load_waypoints(bundled_sketch_path("peg_in_hole", name))
        assert (sketch.task, sketch.strategy) == ("peg_in_hole", name)
        check_fixtures(sketch, cells)
        moves = [s for s in sketch.segments if isinstance(s, Move) and not s.relative]
        poses = [np.array([*s.target, 0.0]) for s in moves]
        # No waypoint presses into the block by more than the 0.5 mm of a pressed slide.
        assert max(float(g.penetration(q)) for q in poses) <= 0.5e-3 + 1e-9, name
        goal = np.asarray(task.goal.pose)
        assert np.linalg.norm(poses[-1][:2] - goal[:2]) <= task.goal.position_tolerance
        assert abs(poses[-1][2] - goal[2]) <= task.goal.angle_tolerance
        # The first waypoint is clear of the block: the person approaches it free.
        assert float(g.penetration(poses[0])) == 0.0


def test_demonstrate_takes_a_strategy_or_a_sketch_of_the_spindle():
    from hds_pbd.demonstrator import demonstrate

    with pytest.raises(InputError, match="not both"):
        demonstrate("head=guided,body=direct-body", waypoints=parse_waypoints(GOOD))
    with pytest.raises(InputError, match="not both"):
        demonstrate()
    peg = bundled_sketch_path("peg_in_hole", "straight-in")
    with pytest.raises(InputError, match="peg_in_hole"):
        demonstrate(waypoints=peg)
    with pytest.raises(InputError, match="no load cell"):
        demonstrate(waypoints=parse_waypoints(GOOD.replace("fixture: right", "fixture: x")))
