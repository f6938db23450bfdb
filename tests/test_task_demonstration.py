"""Demonstrations, monitoring and learning of a built task other than the spindle: the peg
in hole's straight-in sketch on a small build, through the command line."""

import json

import numpy as np
import pytest

from hds_pbd.cli import main
from hds_pbd.contact.formations import SEATED_ID
from hds_pbd.demonstration.waypoints import bundled_sketch_path
from hds_pbd.demonstrator import demonstrate
from hds_pbd.errors import InputError
from hds_pbd.recording import force_columns, load_recording, make_recording
from hds_pbd.task_model import bundled_task_model_path

PEG = str(bundled_task_model_path("peg_in_hole"))
STRAIGHT_IN = str(bundled_sketch_path("peg_in_hole", "straight-in"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def peg_demo(tmp_path_factory):
    """The peg built with 5 seed poses a primitive (a few s), straight-in demonstrated with
    seed 1 (5 s simulated, a few s of wall time)."""
    d = tmp_path_factory.mktemp("peg")
    assert main(["task", "build", PEG, "--out", str(d / "task"), "--seeds", "5"]) == 0
    rec = d / "straight-in.csv"
    argv = ["demonstrate", "--task", str(d / "task"), "--waypoints", STRAIGHT_IN]
    assert main([*argv, "--seed", "1", "--out", str(rec), "--quiet"]) == 0
    return d, d / "task", rec


def test_the_recording_names_its_task_and_load_cell_and_ends_seated(peg_demo):
    _, _, path = peg_demo
    first, columns = path.read_text().splitlines()[:2]
    header = json.loads(first[2:])
    assert header["task"] == "peg_in_hole" and header["load_cells"] == ["block"]
    assert "dimensions" not in header  # the spindle's
    assert header["task_model"]["start_pose"] == [0.003, -0.045, 1.5707963267948966, 0.0]
    assert header["units"]["f_block_x"] == "N" and "fl_x" not in header["units"]
    assert columns.split(",")[:8] == ["t", "x", "y", "theta", "delta", "f_block_x", "f_block_y"] + [
        "truth"
    ]
    rec = load_recording(path)
    assert rec.forces.shape == (len(rec), 2) and rec.load_cells == ("block",)
    assert rec.force_columns == ("f_block_x", "f_block_y")
    # The truth: no contact at the start, the goal at the end (the hand presses the bottom).
    assert rec.truth[0] == "2" and rec.truth[-1] == SEATED_ID and header["seated"] is True
    assert set(rec.frame["truth_loaded"]) <= {"-", "block"}
    assert rec.frame["truth_loaded"].iloc[-1] == "block"
    np.testing.assert_array_equal(rec.frame["vdelta"].astype(float), 0.0)  # a rigid peg
    # The pushes into the block read +y on its load cell (the task frame's axes).
    assert rec.forces[-1, 1] > 0.3


def test_monitor_and_learn_read_it_with_the_tasks_geometric_monitor(peg_demo, capsys):
    d, task, rec = peg_demo
    code, out, err = run(capsys, "monitor", str(rec), "--task", str(task), "--json")
    assert code == 0, err
    report = json.loads(out)
    assert report["monitor"] == "geometric"
    assert report["path"][0] == "2" and report["path"][-1] == SEATED_ID
    assert report["accuracy"] > 0.9
    # No learned monitor trained for the task: refused, naming the weights file, the option
    # and the command that trains it.
    code, _, err = run(capsys, "monitor", str(rec), "--task", str(task), "--monitor", "learned")
    assert code == 2 and "--monitor = 'learned'" in err
    assert f"{task}/monitor/weights.npz" in err
    assert f"`hds-pbd task train-monitor {task}`" in err
    # Without --task the recording of another task is refused, naming file, key and value.
    code, _, err = run(capsys, "monitor", str(rec))
    assert code == 2 and str(rec) in err and "header.load_cells" in err and "block" in err
    demos = d / "demos.csv"
    code, out, err = run(capsys, "learn", str(rec), "--task", str(task), "--out", str(demos))
    assert code == 0, err
    assert out.splitlines()[1].startswith("  straight-in: 2-")
    code, out, err = run(capsys, "plan", str(demos), "--task", str(task), "--all-dispositions")
    assert code == 0, err
    assert "Paths selected from state 2 to 1" in out


def test_errors_name_the_file_and_the_value(peg_demo, tmp_path):
    _, task, _ = peg_demo
    spindle = bundled_sketch_path("spindle", "guided+direct-body")
    with pytest.raises(InputError, match=r"guided\+direct-body.yaml: task = 'spindle'.*peg"):
        demonstrate(waypoints=spindle, task=task)
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(STRAIGHT_IN).read().replace("fixture: block", "fixture: table"))
    with pytest.raises(InputError, match="bad.yaml: segments\\[2\\].push.fixture = 'table'"):
        demonstrate(waypoints=bad, task=task)
    with pytest.raises(InputError, match="strategy"):
        demonstrate("head=guided,body=direct-body", task=task)
    # A recording of one load cell's columns needs its header to name the cell.
    with pytest.raises(ValueError, match=r"forces must have shape \(2, 4\)"):
        make_recording([0, 1], np.zeros((2, 4)), np.zeros((2, 2)))
    assert force_columns(["left", "right"]) == ("fl_x", "fl_y", "fr_x", "fr_y")
    assert force_columns(["a", "b"]) == ("f_a_x", "f_a_y", "f_b_x", "f_b_y")
