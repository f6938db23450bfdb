"""Per-event commands synthesised from demonstrations (for the Discrete Event Controller)."""

import math

import numpy as np
import pytest

from hds_pbd.contact.formations import load_spindle_catalogue
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.control.synthesis import (
    command_table,
    constraint_frame,
    event_segments,
    geometric_command,
    local_geometric_command,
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


def test_each_path_point_carries_the_compression_shown_there():
    # The cap compressed from 0 to 20 mm at 20 mm/s while the part moves 20 mm in +x.
    t = np.arange(0, 2.0, 0.001)
    poses = np.zeros((t.size, 4))
    poses[:, 0] = np.minimum(t, 1.0) * 0.02
    poses[:, 3] = np.minimum(t, 1.0) * 0.02
    truth = [ID["no contact"] if tk < 1.5 else ID["a-4"] for tk in t]
    rec = make_recording(t, poses, np.zeros((t.size, 4)), truth=truth)
    (event,) = synthesise_commands([rec], CAT).values()
    (path,), (compression,) = event.paths, event.compressions
    assert compression.shape == (len(path),)
    # δ rose as x did: at every kept point the compression equals the (smoothed) x.
    np.testing.assert_allclose(compression, path[:, 0], atol=1e-12)
    assert compression[0] == pytest.approx(0.0, abs=5e-4)  # the 50 ms smoothing
    assert compression[-1] == pytest.approx(0.02, abs=5e-4)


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


def _world_velocity(cmd):
    """The command's velocity in the world frame (x, y m/s, θ rad/s); force axes zero."""
    c, s = math.cos(cmd.frame_yaw), math.sin(cmd.frame_yaw)
    vf = [cmd.velocity[i] if cmd.selection[i] else 0.0 for i in (0, 1)]
    return np.array([c * vf[0] - s * vf[1], s * vf[0] + c * vf[1], cmd.velocity[2]])


@pytest.mark.parametrize(
    ("source", "target", "pose"),
    [
        # The head's end face on the left corner B, its corner a on edge 4: let go of B.
        ("B-ab+a-4", "a-4", (-0.0047, -0.0129, -0.3259, 0.0058)),
        # The spindle side on d-5 only: bring the head's corner a onto edge 4.
        ("d-5", "a-4+d-5", (0.0065, -0.0051, -0.2449, 0.0)),
    ],
)
def test_local_geometric_command_opens_and_closes_the_right_gaps(source, target, pose):
    g = TaskGeometry()
    src, dst = ID[source], ID[target]
    cmd = local_geometric_command(CAT, src, dst, pose, geometry=g, speed=0.005, press=2.0)
    a, b = set(CAT.by_id(src).primitives), set(CAT.by_id(dst).primitives)
    q = np.asarray(pose, float)
    v = _world_velocity(cmd)
    assert np.hypot(v[0], v[1]) <= 0.005 + 1e-12
    moved = q + 0.01 * np.array([*v, 0.0])  # 10 ms of the commanded motion
    d0, _ = g.distances(q[None])
    d1, _ = g.distances(moved[None])
    change = {p: float(d1[0, g.index[p]] - d0[0, g.index[p]]) for p in a | b}
    for p in b - a:
        assert change[p] < 0, p  # an added contact's gap closes
    for p in a - b:
        assert change[p] > 0, p  # a removed one's opens
    # Kept contacts are pressed along their normal, force-controlled.
    kept = a & b
    assert (cmd.selection[0] == 0) == bool(kept)
    if kept:
        assert math.hypot(*cmd.force[:2]) == pytest.approx(2.0)


def test_local_geometric_command_without_a_change_is_none():
    q = (0.0, -0.08, 0.0, 0.0)
    assert local_geometric_command(CAT, ID["a-4"], ID["a-4"], q) is None


def test_a_corner_on_the_spindles_side_is_framed_where_it_was_demonstrated():
    # 1 s sliding the spindle's side cd along the right support's corner G at 10 mm/s
    # along the spindle's axis, turned -0.17 rad (the formation's witness pose is turned
    # -1.0 rad), pressing 2 N on the corner; then G-cd+d-5.
    theta = -0.17
    g = TaskGeometry()
    witness = np.array(CAT.by_id(ID["G-cd"]).witness)
    assert abs(witness[2] - theta) > 0.5
    t = np.arange(0, 1.5, 0.001)
    axis = np.array([math.cos(theta), math.sin(theta)])
    poses = np.zeros((t.size, 4))
    poses[:, :2] = witness[:2] - 0.01 * np.minimum(t, 1.0)[:, None] * axis
    poses[:, 2] = theta
    normal = g.force_directions(np.array([*poses[0, :3], 0.0]), "G-cd")[0]
    forces = np.zeros((t.size, 4))
    forces[:, 2:] = 2.0 * normal
    truth = [ID["G-cd"] if tk < 1.0 else ID["G-cd+d-5"] for tk in t]
    cmds = synthesise_commands([make_recording(t, poses, forces, truth=truth)], CAT)
    c = cmds[ID["G-cd"], ID["G-cd+d-5"]].command
    # The frame's x axis is the side's normal at the demonstrated yaw (perpendicular to the
    # spindle's axis there), force-controlled at the demonstrated 2 N; the slide, velocity.
    assert abs(math.sin(c.frame_yaw - theta)) == pytest.approx(1.0, abs=1e-6)
    assert c.selection == (0, 1, 1)
    assert math.hypot(*c.force[:2]) == pytest.approx(2.0, rel=1e-6)
    assert abs(c.force[0]) == pytest.approx(2.0, rel=1e-6)
