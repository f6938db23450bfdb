"""ContactEventLogger in a small Diagram; the event log as DataFrame and CSV."""

import numpy as np
import pandas as pd
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hds_pbd.systems import ContactStateReplay
from hds_pbd.systems.event_log import (
    EVENT_LOG_COLUMNS,
    ContactEventLogger,
    EventLogState,
    EventRow,
    event_log_frame,
    read_event_log,
    spindle_labels,
    write_event_log,
)

POSE = [0.25, -0.01, 0.03, 0.005]
FORCES = [1.5, -0.25, 0.0, 2.0]


def build(times, states, period_s=0.01, labels=None):
    builder = DiagramBuilder()
    replay = builder.AddNamedSystem("replay", ContactStateReplay(times, states))
    logger = builder.AddNamedSystem("log", ContactEventLogger(period_s, labels=labels))
    pose = builder.AddNamedSystem("pose", ConstantVectorSource(POSE))
    left = builder.AddNamedSystem("left", ConstantVectorSource(FORCES[:2]))
    right = builder.AddNamedSystem("right", ConstantVectorSource(FORCES[2:]))
    builder.Connect(replay.GetOutputPort("formation"), logger.GetInputPort("formation"))
    builder.Connect(pose.get_output_port(), logger.GetInputPort("spindle_pose"))
    builder.Connect(left.get_output_port(), logger.GetInputPort("left_force"))
    builder.Connect(right.get_output_port(), logger.GetInputPort("right_force"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    return simulator, logger, logger.GetMyContextFromRoot(simulator.get_context())


def test_ports():
    logger = ContactEventLogger(0.01, labels={})
    assert logger.num_input_ports() == 4 and logger.num_output_ports() == 1
    assert logger.GetInputPort("spindle_pose").size() == 4
    assert logger.GetInputPort("left_force").size() == 2
    assert logger.GetInputPort("right_force").size() == 2
    assert logger.GetOutputPort("events").get_index() == 0
    assert logger.label("21") == "21"
    assert ContactEventLogger(0.01, labels={"21": "a-7"}).label("21") == "a-7"


def test_labels_default_to_the_spindle_tasks():
    logger = ContactEventLogger()
    assert logger.label("21") == spindle_labels()["21"] != "21"
    assert logger.label("no such state") == "no such state"


@pytest.mark.parametrize("period", [0.0, -1.0, float("nan"), "0.01"])
def test_refuses_a_bad_period(period):
    with pytest.raises(ValueError, match="period_s must be finite and > 0"):
        ContactEventLogger(period)


def test_initialization_takes_the_formation_without_a_row():
    simulator, logger, context = build([0.0], ["2"])
    assert logger.GetOutputPort("events").Eval(context) == ()
    held = context.get_abstract_state(0).get_value()
    assert held == EventLogState(current="2", rows=())
    simulator.AdvanceTo(0.5)
    assert logger.GetOutputPort("events").Eval(context) == ()


def test_one_row_per_change_with_pose_forces_and_label():
    simulator, logger, context = build(
        [0.0, 0.1, 0.25, 0.25, 0.4], ["2", "21", "27", "8", "8"], labels={"21": "a-7"}
    )
    simulator.AdvanceTo(0.6)
    rows = logger.GetOutputPort("events").Eval(context)
    assert isinstance(rows, tuple) and all(isinstance(r, EventRow) for r in rows)
    # 21 -> 27 -> 8 at 0.25 is one change seen by the update: 21 -> 8.
    assert [(r.source, r.target, r.label) for r in rows] == [("2", "21", "a-7"), ("21", "8", "8")]
    np.testing.assert_allclose([r.time for r in rows], [0.1, 0.25], atol=1e-12)
    for r in rows:
        assert list(r[4:8]) == POSE and list(r[8:12]) == FORCES
    held = context.get_abstract_state(0).get_value()
    assert held.current == "8" and held.rows == rows


def test_changes_are_seen_at_the_update_period():
    simulator, logger, context = build([0.0, 0.105], ["2", "21"], period_s=0.05)
    simulator.AdvanceTo(0.3)
    (row,) = logger.GetOutputPort("events").Eval(context)
    assert row.time == pytest.approx(0.15)


def test_state_is_in_the_context_only():
    simulator, logger, context = build([0.0, 0.1], ["2", "21"])
    saved = simulator.get_context().Clone()
    simulator.AdvanceTo(0.3)
    assert len(logger.GetOutputPort("events").Eval(context)) == 1
    fresh = logger.GetMyContextFromRoot(saved)
    assert logger.GetOutputPort("events").Eval(fresh) == ()


def test_frame_csv_and_read_back(tmp_path):
    simulator, logger, context = build([0.0, 0.1, 0.3], ["2", "21", "a-7+c-3"])
    simulator.AdvanceTo(0.5)
    rows = logger.GetOutputPort("events").Eval(context)
    frame = event_log_frame(rows)
    assert list(frame.columns) == list(EVENT_LOG_COLUMNS)
    assert frame.shape == (2, 12)
    assert frame["to"].tolist() == ["21", "a-7+c-3"] and frame["from"].tolist() == ["2", "21"]
    assert frame["fl_x"].dtype == np.float64 and frame["fl_x"].tolist() == [1.5, 1.5]
    path = tmp_path / "events.csv"
    write_event_log(rows, path)
    assert path.read_text().splitlines()[0] == ",".join(EVENT_LOG_COLUMNS)
    plain = pd.read_csv(path)
    assert plain.shape == (2, 12) and plain["to"].tolist() == ["21", "a-7+c-3"]
    np.testing.assert_allclose(plain[["x", "y", "theta", "delta"]].to_numpy(), [POSE] * 2)
    back = read_event_log(path)
    assert back["from"].tolist() == ["2", "21"]
    assert back.equals(frame)


def test_frame_of_no_rows_and_of_bad_rows():
    empty = event_log_frame([])
    assert list(empty.columns) == list(EVENT_LOG_COLUMNS) and len(empty) == 0
    tuple_row = (1.0, "2", "21", "a-7", 0, 0, 0, 0, 0, 0, 0, 0)
    assert event_log_frame([tuple_row])["label"].tolist() == ["a-7"]
    with pytest.raises(ValueError, match="row 0 has 3 fields, need 12"):
        event_log_frame([(1.0, "2", "21")])


def test_a_task_logger_has_one_force_input_per_load_cell_and_names_its_columns(tmp_path):
    from hds_pbd.systems.event_log import TaskEventRow, event_log_columns

    builder = DiagramBuilder()
    replay = builder.AddNamedSystem("replay", ContactStateReplay([0.0, 0.05], ["2", "7"]))
    logger = builder.AddNamedSystem(
        "log", ContactEventLogger(0.01, labels={"7": "b-wall"}, load_cells=("block",))
    )
    pose = builder.AddNamedSystem("pose", ConstantVectorSource(POSE))
    block = builder.AddNamedSystem("block", ConstantVectorSource([0.5, -3.0]))
    builder.Connect(replay.GetOutputPort("formation"), logger.GetInputPort("formation"))
    builder.Connect(pose.get_output_port(), logger.GetInputPort("spindle_pose"))
    builder.Connect(block.get_output_port(), logger.GetInputPort("block_force"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    assert logger.num_input_ports() == 3 and logger.load_cells == ("block",)
    (row,) = logger.GetOutputPort("events").Eval(
        logger.GetMyContextFromRoot(simulator.get_context())
    )
    assert isinstance(row, TaskEventRow)
    assert (row.source, row.target, row.label) == ("2", "7", "b-wall")
    assert row.time == pytest.approx(0.05) and row.forces == (0.5, -3.0)
    columns = event_log_columns(("block",))
    assert columns[-2:] == ("f_block_x", "f_block_y") and len(columns) == 10
    path = tmp_path / "events.csv"
    write_event_log([row], path)
    back = read_event_log(path)
    assert list(back.columns) == list(columns)
    assert back["to"].tolist() == ["7"] and back["f_block_y"].tolist() == [-3.0]
    assert event_log_columns(None) == EVENT_LOG_COLUMNS == event_log_columns(("left", "right"))


@pytest.mark.parametrize("cells", [(), ("a", "a")])
def test_a_logger_refuses_bad_load_cells(cells):
    with pytest.raises(ValueError, match="load_cells"):
        ContactEventLogger(0.01, labels={}, load_cells=cells)
