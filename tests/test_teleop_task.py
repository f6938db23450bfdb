"""Teleoperation of a built task other than the spindle: a scripted session on the peg in
hole (built once for the module), its recording in the format of ``hds-pbd demonstrate
--task DIR``, read by ``hds-pbd learn --task DIR``; the limits from the task's geometry."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hds_pbd.cli import main
from hds_pbd.contact.formations import SEATED_ID
from hds_pbd.demonstration.waypoints import bundled_sketch_path
from hds_pbd.errors import InputError
from hds_pbd.metrics import state_path
from hds_pbd.recording import load_recording, save_recording
from hds_pbd.task_model import bundled_task_model_path, load_task_model
from hds_pbd.teleop import (
    MakeTeleopDiagram,
    ScriptedInput,
    TeleopCommand,
    TeleopLimits,
    parse_teleop_script,
    run_teleop,
    task_limits,
)

ROOT = Path(__file__).resolve().parents[1]
PEG = str(bundled_task_model_path("peg_in_hole"))
KP = (2000.0, 2000.0, 50.0)  # the free_spindle scenario's hand gains
# The peg: 20 mm wide, its corners 31.6 mm from its centre.
RADIUS = math.hypot(0.030, 0.010)
LEAD = (0.005, KP[0] * 0.005 * RADIUS / KP[2])

# The tip brought onto the block's front face 3 mm right of the centre line (its right
# corner beside the mouth), then moved over the hole and pushed in to the bottom.
PEG_SCRIPT = """\
steps:
  - {t: 0.0, vy: 0.02}
  - {t: 0.8}
  - {t: 1.0, dx: -0.003}
  - {t: 1.2, vy: 0.02}
"""


@pytest.fixture(scope="module")
def peg(tmp_path_factory):
    """The peg in hole built (about 20 s), and a scripted teleoperation of it."""
    d = tmp_path_factory.mktemp("teleop_peg")
    task = d / "task"
    assert main(["task", "build", PEG, "--out", str(task)]) == 0
    device = parse_teleop_script(PEG_SCRIPT, "peg.yaml")
    session = run_teleop(device, task=task, time_limit=8.0, seated_hold=0.3)
    return d, task, session


def test_scripted_session_drives_the_peg_into_the_hole_and_ends_seated(peg):
    _, _, session = peg
    rec = session.recording
    assert session.stop_reason == "seated"
    assert 3.0 < session.simulated_s < 4.0
    path = state_path(rec.truth)
    assert path[0] == "2" and path[-1] == SEATED_ID and len(path) >= 3
    assert rec.header["seated"] is True
    # On the way the peg touched the block's front face beside the mouth, loading its cell.
    labels = rec.header["truth_formations"]
    touched = [fid for fid in path[1:-1] if fid != "2"]
    assert touched and all("mouth_right" in labels[fid] for fid in touched)
    loaded = rec.frame["truth_loaded"].astype(str)
    assert set(loaded) == {"-", "block"} and loaded.iloc[-1] == "block"
    # Starts at the task's start pose; ends on the hole's bottom, at the goal.
    true = rec.frame[["truth_x", "truth_y", "truth_theta"]].astype(float).to_numpy()
    np.testing.assert_allclose(true[0], [0.003, -0.045, math.pi / 2], atol=1e-9)
    assert np.all(np.abs(true[-1] - [0.0, 0.010, math.pi / 2]) <= [5e-4, 2e-4, 0.03])
    # The leash from the peg's width: the set-point leads the sensed pose by at most 5 mm
    # at each poll (the true pose: the 0.5 mm sensor noise and 20 ms at the set-point's
    # rate more), so the hand presses on the bottom with about kp x 5 mm = 10 N.
    cmd = rec.frame[["cmd_x", "cmd_y", "cmd_theta"]].astype(float).to_numpy()
    lead = np.linalg.norm(cmd[:, :2] - true[:, :2], axis=1)
    assert lead.max() < LEAD[0] + 0.001
    assert np.median(lead[rec.times > session.simulated_s - 0.15]) == pytest.approx(
        LEAD[0], abs=3e-4
    )
    assert np.abs(cmd[:, 2] - true[:, 2]).max() < LEAD[1]
    assert 8.0 < rec.forces[-1, 1] < 12.0
    assert np.abs(rec.forces).max() < 12.0


def test_recording_has_the_format_of_demonstrate_task_and_learn_reads_it(peg, capsys):
    d, task, session = peg
    path = d / "teleop.csv"
    save_recording(session.recording, path)
    rec = load_recording(path)
    assert rec == session.recording
    demo = d / "straight-in.csv"
    sketch = str(bundled_sketch_path("peg_in_hole", "straight-in"))
    argv = ["demonstrate", "--task", str(task), "--waypoints", sketch, "--out", str(demo)]
    assert main([*argv, "--quiet"]) == 0
    capsys.readouterr()
    shown = load_recording(demo)
    h, hd = rec.header, shown.header
    # The same columns but the plan's segment (teleoperation: the set-point's cmd_*).
    assert [c for c in shown.frame.columns if c != "segment"] == [
        c for c in rec.frame.columns if not c.startswith("cmd_")
    ]
    assert rec.force_columns == ("f_block_x", "f_block_y") and rec.load_cells == ("block",)
    assert h["task"] == hd["task"] == "peg_in_hole"
    assert h["load_cells"] == hd["load_cells"] == ["block"]
    assert h["task_model"] == hd["task_model"] and "dimensions" not in h
    assert h["noise"] == hd["noise"]  # the task model's sensors
    assert h["strategy"] == "teleoperation" and h["device"] == "script"
    assert {k: v for k, v in h["units"].items() if not k.startswith("cmd_")} == {
        k: v for k, v in hd["units"].items() if k != "segment"
    }
    assert h["limits"]["lead"] == pytest.approx(list(LEAD))
    main(["monitor", str(path), "--task", str(task), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert report["path"][0] == "2" and report["path"][-1] == SEATED_ID
    demos = d / "demos.csv"
    code = main(["learn", str(path), str(demo), "--task", str(task), "--out", str(demos)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "  teleop: 2-" in out and "  straight-in: 2-" in out
    assert demos.is_file()


def test_limits_come_from_the_tasks_geometry(peg):
    _, task, _ = peg
    limits = task_limits(load_task_model(PEG), KP)
    assert limits.lead == pytest.approx(LEAD)
    # The task region's x and its y up to the hole's bottom, the open front closed one
    # peg diameter in front of the block; the region's yaw.
    np.testing.assert_allclose(limits.workspace, [-0.06, 0.06, -2 * RADIUS, 0.04, 0.0, math.pi])
    assert (limits.max_speed, limits.max_queue) == (TeleopLimits().max_speed, (0.02, 0.2))
    # The diagram uses them, and exports the block's load cell.
    diagram = MakeTeleopDiagram("free_spindle", ScriptedInput([(0.0, TeleopCommand())]), task=task)
    assert diagram.GetSubsystemByName("teleop").limits == limits
    assert diagram.GetOutputPort("sensors.block_force").size() == 2
    assert not diagram.HasOutputPort("sensors.left_force")


def test_a_directory_that_is_no_built_task_is_an_input_error(tmp_path):
    device = ScriptedInput([(0.0, TeleopCommand(finish=True))])
    with pytest.raises(InputError) as e:
        run_teleop(device, task=tmp_path / "nope")
    assert (
        str(e.value) == f"{tmp_path / 'nope'}: not a directory (a built task: hds-pbd task build)"
    )
    with pytest.raises(InputError, match=r"build\.json"):
        run_teleop(device, task=tmp_path)


def test_teleoperate_script_takes_a_task(peg, tmp_path):
    _, task, _ = peg
    script = tmp_path / "s.yaml"
    script.write_text("steps:\n  - {t: 0.0, vy: 0.01}\n  - {t: 0.3, finish: true}\n")
    out, page = tmp_path / "rec.csv", tmp_path / "rec.html"
    argv = ["--script", str(script), "--out", str(out), "--html", str(page), "--task", str(task)]
    done = subprocess.run(
        [sys.executable, "scripts/teleoperate.py", *argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ, DRAKE_ALLOW_NETWORK="meshcat"),  # the local server alone
    )
    assert done.returncode == 0, done.stderr
    assert "stopped: finish" in done.stdout and f"wrote {out}" in done.stdout
    rec = load_recording(out)
    assert rec.header["task"] == "peg_in_hole" and rec.load_cells == ("block",)
    assert rec.times[-1] == pytest.approx(0.3) and "<html" in page.read_text().lower()
    bad = subprocess.run(
        [sys.executable, "scripts/teleoperate.py", "--script", str(script), "--no-meshcat"]
        + ["--out", str(out), "--task", str(tmp_path / "nope")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert f"{tmp_path / 'nope'}: --task: not a directory" in bad.stderr
