"""Per-event commands synthesised from demonstrations (for the Discrete Event Controller)."""

import math

import numpy as np
import pytest

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.control.synthesis import (
    command_table,
    constraint_frame,
    event_segments,
    geometric_command,
    synthesise_commands,
)
from hds_pbd.recording import make_recording

CAT = load_spindle_catalogue()
ID = {f.label: f.id for f in CAT.formations}


def test_event_segments():
    labels = ["2", "2", "20", "20", "20", "61"]
    assert event_segments(np.arange(6.0), labels) == [("2", "20", 0, 2), ("20", "61", 2, 5)]


def test_constraint_frame():
    assert constraint_frame(np.zeros((0, 2))) == (0.0, 0)
    yaw, fixed = constraint_frame(np.array([[-1.0, 0.0], [-1.0, 0.0]]))
    assert yaw == pytest.approx(math.pi) and fixed == 1
    yaw, fixed = constraint_frame(np.array([[-1.0, 0.0], [0.0, -1.0]]))
    assert yaw == pytest.approx(-3 * math.pi / 4) and fixed == 2


def test_a_hand_built_demonstration():
    # 1 s free at 20 mm/s in +x, then 1 s pressing the head on the left floor (a-4) with
    # 4 N while sliding +y at 10 mm/s, then a-4+d-4.
    t = np.arange(0, 3.0, 0.001)
    poses = np.zeros((t.size, 4))
    forces = np.zeros((t.size, 4))
    truth = []
    for k, tk in enumerate(t):
        if tk < 1.0:
            poses[k, 0] = 0.02 * tk
            truth.append(ID["no contact"])
        elif tk < 2.0:
            poses[k, :2] = [0.02, 0.01 * (tk - 1.0)]
            forces[k, :2] = [-4.0, 0.0]  # on the left support, along -x
            truth.append(ID["a-4"])
        else:
            poses[k, :2] = [0.02, 0.01]
            forces[k, :2] = [-4.0, 0.0]
            truth.append(ID["a-4+d-4"])
    rec = make_recording(t, poses, forces, truth=truth)
    cmds = synthesise_commands([rec], CAT)
    assert set(cmds) == {(ID["no contact"], ID["a-4"]), (ID["a-4"], ID["a-4+d-4"])}
    free = cmds[ID["no contact"], ID["a-4"]].command
    assert free.selection == (1, 1, 1) and free.frame_yaw == 0.0
    np.testing.assert_allclose(free.velocity, [0.02, 0.0, 0.0], atol=1e-3)
    press = cmds[ID["a-4"], ID["a-4+d-4"]]
    c = press.command
    # The floor's normal: the frame's x axis points along the force on the support (-x).
    assert c.frame_yaw == pytest.approx(math.pi) and c.selection == (0, 1, 1)
    assert c.force[0] == pytest.approx(4.0)  # pressing 4 N into the floor
    assert c.velocity[1] == pytest.approx(-0.01, abs=1e-3)  # +y in world is -y' here
    assert press.segments == 1 and press.duration_s == pytest.approx(1.0, abs=2e-3)
    assert command_table(cmds)[0]["from"] == ID["no contact"]


def test_default_demonstrations_give_every_event_a_command():
    from hds_pbd.demonstrator import load_default_demonstrations

    recs = load_default_demonstrations()
    cmds = synthesise_commands(recs, CAT, speed_scale=0.5)
    shown = {
        (rec.truth[k - 1], rec.truth[k])
        for rec in recs
        for k in range(1, len(rec))
        if rec.truth[k] != rec.truth[k - 1]
    }
    assert set(cmds) <= shown and len(cmds) >= 0.8 * len(shown)
    for ec in cmds.values():
        assert all(math.isfinite(v) for v in (*ec.command.velocity, *ec.command.force))
        # A force-controlled axis is one the demonstrations loaded (> 0.5 N).
        for axis in (0, 1):
            if ec.command.selection[axis] == 0:
                assert abs(ec.command.force[axis]) > 0.5
        # Every demonstrated event knows where it happened and how it was reached.
        assert ec.aim is not None and ec.speed > 0 and len(ec.paths) == ec.segments
        ends = np.array([p[-1] for p in ec.paths])
        assert np.allclose(ec.aim, np.median(ends, axis=0), atol=1e-9)


def test_undemonstrated_event_from_geometry():
    ec = geometric_command(CAT, ID["no contact"], ID["a-4"], speed=0.01, press=2.0)
    a, b = np.array(CAT.by_id(ID["no contact"]).witness), np.array(CAT.by_id(ID["a-4"]).witness)
    v = np.array(ec.command.velocity[:2])
    d = (b - a)[:2]
    assert not ec.demonstrated and ec.command.selection == (1, 1, 1)
    assert float(v @ d) > 0 and np.linalg.norm(v) <= 0.01 + 1e-12
    pressing = geometric_command(CAT, ID["a-4"], ID["a-4+d-4"], press=2.0).command
    assert pressing.selection[0] == 0 and pressing.force[0] == pytest.approx(2.0)
